// The status file's parts: the last minute of latencies and their percentiles, the JSON
// report and its reader, the atomic replacement of the file, and `--status`'s printout.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "alloc_counter.h"
#include "app/config.h"
#include "app/json.h"
#include "app/latency.h"
#include "app/status.h"
#include "test_data.h"

namespace am::app {
namespace {

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

TEST(LatencyWindow, NearestRankPercentilesOfTheSamples) {
    LatencyWindow w(0);
    LatencyWindow::Scratch scratch;
    // 1..100 ms, in a shuffled order, one sample every 10 ms.
    for (int i = 0; i < 100; ++i) {
        const int v = (i * 37) % 100 + 1;
        w.add(1'000'000 + i * 10'000, v * 1000);
    }
    const Percentiles p = w.percentiles(2'000'000, 60'000'000, scratch);
    EXPECT_EQ(p.samples, 100);
    EXPECT_DOUBLE_EQ(p.p50Ms, 50.0);
    EXPECT_DOUBLE_EQ(p.p95Ms, 95.0);
    EXPECT_DOUBLE_EQ(p.p99Ms, 99.0);

    // A single sample is every percentile.
    LatencyWindow one(0);
    one.add(5'000'000, 1234);
    const Percentiles q = one.percentiles(5'000'000, 60'000'000, scratch);
    EXPECT_EQ(q.samples, 1);
    EXPECT_DOUBLE_EQ(q.p50Ms, 1.234);
    EXPECT_DOUBLE_EQ(q.p99Ms, 1.234);

    // None: zero samples.
    LatencyWindow none(0);
    EXPECT_EQ(none.percentiles(5'000'000, 60'000'000, scratch).samples, 0);
}

TEST(LatencyWindow, KeepsOnlyTheLastMinute) {
    LatencyWindow w(0);
    LatencyWindow::Scratch scratch;
    // 90 s of samples, one a second: the old ones are 100 ms, the last minute's 5 ms.
    for (int s = 1; s <= 90; ++s) w.add(int64_t{s} * 1'000'000, s <= 30 ? 100'000 : 5'000);
    const Percentiles p = w.percentiles(90'000'000, 60'000'000, scratch);
    EXPECT_EQ(p.samples, 60);  // 31..90 s
    EXPECT_DOUBLE_EQ(p.p99Ms, 5.0) << "the samples older than a minute are left out";
    // A minute later with nothing new, the window is empty.
    EXPECT_EQ(w.percentiles(151'000'000, 60'000'000, scratch).samples, 0);
}

TEST(LatencyWindow, HoldsTheNewestSamplesWhenFullAndClampsValues) {
    LatencyWindow w(0);
    LatencyWindow::Scratch scratch;
    const int n = LatencyWindow::kCapacity + 1000;
    for (int i = 0; i < n; ++i) w.add(1'000'000 + i, i < 1000 ? 900'000 : 2'000);
    const Percentiles p = w.percentiles(2'000'000, 60'000'000, scratch);
    EXPECT_EQ(p.samples, LatencyWindow::kCapacity);
    EXPECT_DOUBLE_EQ(p.p99Ms, 2.0) << "the oldest 1000 were overwritten";

    LatencyWindow big(0);
    big.add(1'000'000, int64_t{3600} * 1'000'000);  // an hour: kept as 16.7 s
    big.add(1'000'000, -5);                         // a clock step: kept as 0
    const Percentiles b = big.percentiles(1'000'000, 60'000'000, scratch);
    EXPECT_EQ(b.samples, 2);
    EXPECT_NEAR(b.p99Ms, 16777.215, 1e-9);
    EXPECT_DOUBLE_EQ(b.p50Ms, 0.0);
}

// The per-frame side and the once-a-second side allocate nothing.
TEST(LatencyWindow, AddPercentilesAndTheReportAllocateNothing) {
    LatencyWindow w(0);
    LatencyWindow::Scratch scratch;
    StatusReport r;
    char buf[8192];
    const long before = test::allocations();
    for (int i = 0; i < 10000; ++i) w.add(1'000'000 + i * 1000, 3000 + i % 7);
    const Percentiles p = w.percentiles(12'000'000, 60'000'000, scratch);
    r.latency[kStageTrack] = p;
    const size_t n = formatStatusJson(r, buf, sizeof buf);
    EXPECT_EQ(test::allocations() - before, 0);
    EXPECT_GT(n, 0u);
    EXPECT_EQ(p.samples, LatencyWindow::kCapacity);
}

StatusReport sampleReport() {
    StatusReport r;
    r.version = "1.2.3";
    r.pid = 4242;
    r.writtenUnixMs = 1766050000123;
    r.uptimeS = 3725.5;
    r.state = "TRACK";
    r.visitorsToday = 3;
    r.visitorsTotal = 7;
    r.fpsIn = 30.04;
    r.fpsProcessed = 29.5;
    r.fpsOut = 29.25;
    r.latency[kStageTrack] = {1800, 4.25, 6.5, 9.125};
    r.latency[kStageCaptureToPresent] = {1790, 20, 28, 31};
    r.captured = 1000;
    r.processed = 990;
    r.rendered = 980;
    r.dropped = 10;
    r.corrupt = 1;
    r.cameraUri = "file:/clips/a \"b\"\\c.y4m?loop=1";
    r.cameraRestarts = 2;
    r.cameraStalls = 1;
    r.cameraReconnects = 1;
    r.configPath = "/etc/avatar-mirror/avatar-mirror.toml";
    r.reloads = 4;
    r.reloadFailures = 1;
    return r;
}

TEST(StatusReport, IsJsonWithEveryField) {
    char buf[8192];
    const size_t n = formatStatusJson(sampleReport(), buf, sizeof buf);
    ASSERT_GT(n, 0u);
    auto j = parseJson(std::string_view(buf, n));
    ASSERT_TRUE(j.ok()) << j.error() << "\n" << buf;
    auto number = [&](const char* path) {
        const JsonValue* v = j->find(path);
        EXPECT_TRUE(v && v->isNumber()) << path;
        return v && v->isNumber() ? v->number : -1;
    };
    EXPECT_EQ(j->find("version")->string, "1.2.3");
    EXPECT_EQ(number("pid"), 4242);
    EXPECT_EQ(number("written_unix_ms"), 1766050000123.0);
    EXPECT_DOUBLE_EQ(number("uptime_s"), 3725.5);
    EXPECT_EQ(j->find("state")->string, "TRACK");
    EXPECT_EQ(number("visitors_today"), 3);
    EXPECT_EQ(number("visitors_total"), 7);
    EXPECT_DOUBLE_EQ(number("fps.in"), 30.0);
    EXPECT_DOUBLE_EQ(number("fps.processed"), 29.5);
    EXPECT_DOUBLE_EQ(number("fps.out"), 29.2);  // one decimal, rounded half to even
    EXPECT_EQ(number("latency_window_s"), 60);
    EXPECT_EQ(number("latency_ms.track.samples"), 1800);
    EXPECT_DOUBLE_EQ(number("latency_ms.track.p50"), 4.25);
    EXPECT_DOUBLE_EQ(number("latency_ms.track.p95"), 6.5);
    EXPECT_DOUBLE_EQ(number("latency_ms.track.p99"), 9.125);
    EXPECT_DOUBLE_EQ(number("latency_ms.capture_to_present.p95"), 28);
    // A stage without samples has null percentiles, not a made-up 0.
    EXPECT_EQ(number("latency_ms.draw.samples"), 0);
    ASSERT_NE(j->find("latency_ms.draw.p50"), nullptr);
    EXPECT_EQ(j->find("latency_ms.draw.p50")->type, JsonValue::Type::Null);
    for (const char* stage : {"track", "draw", "present", "capture_to_track", "capture_to_present"})
        EXPECT_NE(j->find(std::string("latency_ms.") + stage), nullptr) << stage;
    EXPECT_EQ(number("frames.captured"), 1000);
    EXPECT_EQ(number("frames.processed"), 990);
    EXPECT_EQ(number("frames.rendered"), 980);
    EXPECT_EQ(number("frames.dropped"), 10);
    EXPECT_EQ(number("frames.corrupt"), 1);
    EXPECT_EQ(j->find("camera.uri")->string, "file:/clips/a \"b\"\\c.y4m?loop=1");
    EXPECT_EQ(number("camera.restarts"), 2);
    EXPECT_EQ(number("camera.stalls"), 1);
    EXPECT_EQ(number("camera.reconnects"), 1);
    EXPECT_EQ(j->find("config.path")->string, "/etc/avatar-mirror/avatar-mirror.toml");
    EXPECT_EQ(number("config.reloads"), 4);
    EXPECT_EQ(number("config.reload_failures"), 1);
}

TEST(StatusReport, TooSmallABufferIsRefusedNotTruncated) {
    char buf[100];
    EXPECT_EQ(formatStatusJson(sampleReport(), buf, sizeof buf), 0u);
}

TEST(Json, RefusesWhatIsNotOneJsonValue) {
    for (const char* bad :
         {"", "{", "{\"a\":1,}", "[1,]", "{\"a\" 1}", "{'a':1}", "01", "1.", "-", "nan", "\"abc",
          "\"a\nb\"", "{\"a\":1} x", "tru", "\"\\x\"", "\"\\u12g4\"", "1e999"}) {
        auto j = parseJson(bad);
        EXPECT_FALSE(j.ok()) << "accepted: " << bad;
        if (!j.ok()) {
            EXPECT_EQ(j.error().rfind("json: offset ", 0), 0u) << j.error();
        }
    }
    std::string deep(100, '[');
    EXPECT_FALSE(parseJson(deep + std::string(100, ']')).ok()) << "nesting is bounded";
    auto ok = parseJson(" {\"a\": [1, -2.5e1, true, false, null, \"\\u00e9\\n\"], \"b\": {}} ");
    ASSERT_TRUE(ok.ok()) << ok.error();
    const JsonValue* a = ok->find("a");
    ASSERT_NE(a, nullptr);
    ASSERT_EQ(a->array.size(), 6u);
    EXPECT_DOUBLE_EQ(a->array[1].number, -25);
    EXPECT_EQ(a->array[5].string, "\xc3\xa9\n");
    EXPECT_EQ(ok->find("b")->type, JsonValue::Type::Object);
}

// rename() replaces the file whole: a reader holding the old file keeps reading the old
// text, the path shows the new one, and no temporary is left behind.
TEST(StatusFile, IsReplacedWholeByRename) {
    const std::string dir = test::scratchDir("status_file");
    const StatusFile file(dir + "/status.json");
    ASSERT_TRUE(file.write("{\"n\": 1}\n", 9).ok());
    EXPECT_EQ(readFile(dir + "/status.json"), "{\"n\": 1}\n");
    struct stat first {};
    ASSERT_EQ(stat((dir + "/status.json").c_str(), &first), 0);
    EXPECT_EQ(first.st_mode & 0777, 0644u) << "readable by a technician whatever the umask";

    std::ifstream reader(dir + "/status.json");
    ASSERT_TRUE(file.write("{\"n\": 22}\n", 10).ok());
    std::string old;
    std::getline(reader, old);
    EXPECT_EQ(old, "{\"n\": 1}") << "the reader's file is not rewritten under it";
    EXPECT_EQ(readFile(dir + "/status.json"), "{\"n\": 22}\n");
    struct stat second {};
    ASSERT_EQ(stat((dir + "/status.json").c_str(), &second), 0);
    EXPECT_NE(first.st_ino, second.st_ino) << "a new file took the name";
    EXPECT_FALSE(std::filesystem::exists(dir + "/status.json.tmp"));

    const StatusFile nowhere(dir + "/missing/status.json");
    const Status s = nowhere.write("{}", 2);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error(), "status " + dir +
                             "/missing/status.json.tmp: cannot write: No such file "
                             "or directory");
}

std::string printed(const std::string& path, int& code, std::string& error) {
    char* text = nullptr;
    size_t size = 0;
    FILE* out = open_memstream(&text, &size);
    code = printStatus(path, out, error);
    std::fclose(out);
    std::string s(text, size);
    std::free(text);
    return s;
}

TEST(PrintStatus, PrintsEachFieldReadably) {
    const std::string dir = test::scratchDir("status_print");
    StatusReport r = sampleReport();
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    r.writtenUnixMs = static_cast<int64_t>(now.tv_sec) * 1000;
    char buf[8192];
    const size_t n = formatStatusJson(r, buf, sizeof buf);
    ASSERT_TRUE(StatusFile(dir + "/s.json").write(buf, n).ok());
    int code = -1;
    std::string error;
    const std::string out = printed(dir + "/s.json", code, error);
    EXPECT_EQ(code, 0) << error;
    EXPECT_TRUE(error.empty()) << error;
    std::printf("%s", out.c_str());
    for (const char* expect :
         {"avatar-mirror 1.2.3, pid 4242, up 1h 02m 05s", "state        TRACK\n",
          "visitors     3 today (7 since start)", "fps          in 30.0, processed 29.5, out 29.2",
          "p50 / p95 / p99 over the last 60 s",
          "  track                    4.25     6.50     9.12   (1800)",
          "  draw                        -        -        -   (0)",
          "frames       captured 1000, processed 990, rendered 980, dropped 10, corrupt 1",
          "camera       file:/clips/a \"b\"\\c.y4m?loop=1: restarts 2 (stalls 1, reconnects 1)",
          "config       /etc/avatar-mirror/avatar-mirror.toml: reloads 4, failed 1"})
        EXPECT_NE(out.find(expect), std::string::npos) << "missing: " << expect << "\n" << out;
}

TEST(PrintStatus, StaleMissingAndForeignFilesAreOneLineAndExit1) {
    const std::string dir = test::scratchDir("status_print_bad");
    StatusReport r = sampleReport();  // written in December 2025: stale
    char buf[8192];
    const size_t n = formatStatusJson(r, buf, sizeof buf);
    ASSERT_TRUE(StatusFile(dir + "/old.json").write(buf, n).ok());
    int code = -1;
    std::string error;
    std::string out = printed(dir + "/old.json", code, error);
    EXPECT_EQ(code, 1);
    EXPECT_NE(out.find("state        TRACK"), std::string::npos) << "still printed";
    EXPECT_NE(error.find("s ago: avatar-mirror is not running or not responding"),
              std::string::npos)
        << error;

    struct Case {
        std::string path;
        std::string content;  // empty: do not create
        const char* expect;
    };
    std::filesystem::create_directories(dir + "/adir");
    const Case cases[] = {
        {dir + "/none.json", "",
         "cannot open: No such file or directory (is avatar-mirror running?)"},
        {dir + "/adir", "", "not a regular file"},
        {dir + "/text.json", "hello\n", "not a status file: json: offset 0"},
        {dir + "/other.json", "{\"a\": 1}", "not a status file: no \"version\""},
        {dir + "/cut.json", std::string(buf, n / 2), "not a status file: json: offset"},
    };
    for (const Case& c : cases) {
        if (!c.content.empty()) std::ofstream(c.path) << c.content;
        error.clear();
        out = printed(c.path, code, error);
        EXPECT_EQ(code, 1) << c.path;
        EXPECT_TRUE(out.empty()) << out;
        EXPECT_NE(error.find(c.expect), std::string::npos) << error;
        EXPECT_EQ(error.find('\n'), std::string::npos) << error;
        EXPECT_EQ(error.rfind("status " + c.path, 0), 0u) << error;
    }
}

TEST(Config, StatusKeyAndChangedKeys) {
    Config a;
    EXPECT_EQ(a.log.status, "") << "no status file unless configured";
    Config b = a;
    ASSERT_TRUE(
        parseConfig("[log]\nstatus = \"/run/avatar-mirror/status.json\"\n[camera]\nfps = 15\n",
                    "t.toml", b)
            .ok());
    EXPECT_EQ(b.log.status, "/run/avatar-mirror/status.json");
    const std::vector<std::string> changed = changedKeys(a, b);
    ASSERT_EQ(changed.size(), 2u);
    EXPECT_EQ(changed[0], "camera.fps");
    EXPECT_EQ(changed[1], "log.status");
    EXPECT_TRUE(changedKeys(b, b).empty());
    Config c = a;
    c.avatar.skin[1] = 0.5;
    EXPECT_EQ(changedKeys(a, c), std::vector<std::string>{"avatar.skin"});
}

}  // namespace
}  // namespace am::app
