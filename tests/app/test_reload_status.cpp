// The running appliance as a technician meets it: SIGHUP reloads the configuration
// (restarting only what changed, keeping the running one when the new file is bad) and the
// status file says what the mirror is doing. The process runs in the background on the
// bundled clip, looped, at the clip's own rate; everything is checked through its log and
// its status file, never by how fast the machine is.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "app/json.h"
#include "core/handles.h"
#include "core/image_io.h"
#include "process.h"
#include "test_data.h"

namespace am {
namespace {

const std::string kClip = test::dataPath("bu_ssm9/ssm9.mpg");

using test::readFile;
using test::waitFor;

void writeFile(const std::string& path, const std::string& text) {
    // Written beside and renamed, as an editor saving the file would leave it whole.
    std::ofstream(path + ".new") << text;
    std::rename((path + ".new").c_str(), path.c_str());
}

// Everything an open file holds from its current offset.
std::string readAll(int fd) {
    std::string text;
    char buffer[4096];
    for (ssize_t n; (n = ::read(fd, buffer, sizeof buffer)) > 0;) text.append(buffer, size_t(n));
    return text;
}

std::vector<std::string> linesWith(const std::string& text, const std::string& needle) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (line.find(needle) != std::string::npos) out.push_back(line);
    return out;
}

// The status file parsed, or an empty object when it is missing (or, which never happens
// with rename, torn).
app::JsonValue status(const std::string& path) {
    auto j = app::parseJson(readFile(path));
    return j ? *j : app::JsonValue{};
}

double number(const app::JsonValue& j, const char* path) {
    const app::JsonValue* v = j.find(path);
    return v && v->isNumber() ? v->number : -1;
}

std::string mirrorVersion() {
    const auto r = test::runProcess({AM_MIRROR_EXE, "--version"});
    return r.out.substr(r.out.find(' ') + 1, r.out.find('\n') - r.out.find(' ') - 1);
}

// A good file changed under the running mirror takes effect at SIGHUP; keys outside the
// camera's device restart nothing of the camera (its frames keep coming, restarts stay 0);
// a camera change restarts the camera once; a bad file is one line naming file, line and
// key, and the mirror runs on with what it had.
TEST(MirrorProcessReload, SighupAppliesAGoodFileAndKeepsTheCamera) {
    const std::string dir = test::scratchDir("mirror_reload");
    const std::string config = dir + "/mirror.toml";
    const std::string camera = "[camera]\nuri = \"file:" + kClip + "?loop=1\"\n";
    writeFile(config, camera + "[display]\nuri = \"none\"\n[log]\nstats_every_s = 0\nstatus = \"" +
                          dir + "/first.json\"\n");
    test::BackgroundProcess mirror({AM_MIRROR_EXE, "--config", config}, dir + "/out.txt",
                                   dir + "/err.txt");
    ASSERT_TRUE(mirror.started());
    ASSERT_TRUE(
        waitFor([&] { return number(status(dir + "/first.json"), "frames.processed") > 0; }, 120))
        << readFile(dir + "/err.txt");

    // 1. Another status path, a stats line every second and a tracker setting: the tracker
    //    is made again, the camera is left alone.
    writeFile(config, camera +
                          "[display]\nuri = \"none\"\n[tracker]\ndetect_every = 2\n[log]\n"
                          "stats_every_s = 1\nstatus = \"" +
                          dir + "/second.json\"\n");
    mirror.signal(SIGHUP);
    ASSERT_TRUE(
        waitFor([&] { return number(status(dir + "/second.json"), "config.reloads") == 1; }, 60))
        << readFile(dir + "/err.txt");
    const double processedAtReload = number(status(dir + "/second.json"), "frames.processed");
    // Frames keep coming from the same camera: processed grows, no restart is counted.
    ASSERT_TRUE(waitFor(
        [&] {
            return number(status(dir + "/second.json"), "frames.processed") > processedAtReload + 5;
        },
        60))
        << readFile(dir + "/err.txt");
    // A stats line with the percentiles, now that stats_every_s = 1 took effect.
    ASSERT_TRUE(
        waitFor([&] { return !linesWith(readFile(dir + "/err.txt"), "stats: ").empty(); }, 60));
    {
        const app::JsonValue s = status(dir + "/second.json");
        EXPECT_EQ(number(s, "camera.restarts"), 0);
        EXPECT_EQ(number(s, "config.reload_failures"), 0);
        const std::string err = readFile(dir + "/err.txt");
        const auto reloaded = linesWith(err, "reloaded:");
        ASSERT_EQ(reloaded.size(), 1u) << err;
        EXPECT_NE(reloaded[0].find("config " + config +
                                   " reloaded: tracker.detect_every, "
                                   "log.stats_every_s, log.status changed; restarting tracker"),
                  std::string::npos)
            << reloaded[0];
        EXPECT_TRUE(linesWith(err, "restarted by a reload").empty()) << err;
        EXPECT_TRUE(linesWith(err, "restarting,").empty()) << err;
        const auto stats = linesWith(err, "stats: ");
        EXPECT_NE(stats.back().find("ms p50/p95/p99 over 60 s: track "), std::string::npos)
            << stats.back();
        EXPECT_NE(stats.back().find(", capture-to-track "), std::string::npos) << stats.back();
    }

    // 2. The camera's rate: the camera, and only it, is restarted, once.
    writeFile(config,
              "[camera]\nuri = \"file:" + kClip +
                  "?loop=1&fps=15\"\n[display]\nuri = "
                  "\"none\"\n[tracker]\ndetect_every = 2\n[log]\nstats_every_s = 1\nstatus = \"" +
                  dir + "/second.json\"\n");
    mirror.signal(SIGHUP);
    ASSERT_TRUE(
        waitFor([&] { return number(status(dir + "/second.json"), "camera.restarts") == 1; }, 60))
        << readFile(dir + "/err.txt");
    {
        const std::string err = readFile(dir + "/err.txt");
        const auto reloaded = linesWith(err, "reloaded:");
        ASSERT_EQ(reloaded.size(), 2u) << err;
        EXPECT_NE(reloaded[1].find("camera.uri changed; restarting camera"), std::string::npos)
            << reloaded[1];
        EXPECT_EQ(linesWith(err, "at 15.00 fps (restarted by a reload)").size(), 1u) << err;
        const double processed = number(status(dir + "/second.json"), "frames.processed");
        ASSERT_TRUE(waitFor(
            [&] {
                return number(status(dir + "/second.json"), "frames.processed") > processed + 5;
            },
            60))
            << "frames come from the new camera";
    }

    // 3. A bad file: one line naming the file, the line and the key; the rest runs on.
    const std::string before = readFile(dir + "/err.txt");
    writeFile(config, "[camera]\nwidht = 3\n");
    mirror.signal(SIGHUP);
    ASSERT_TRUE(waitFor(
        [&] { return number(status(dir + "/second.json"), "config.reload_failures") == 1; }, 60))
        << readFile(dir + "/err.txt");
    {
        const double processed = number(status(dir + "/second.json"), "frames.processed");
        ASSERT_TRUE(waitFor(
            [&] {
                return number(status(dir + "/second.json"), "frames.processed") > processed + 5;
            },
            60))
            << "still running on the old configuration";
        const app::JsonValue s = status(dir + "/second.json");
        EXPECT_EQ(number(s, "camera.restarts"), 1);
        EXPECT_EQ(number(s, "config.reloads"), 2);
        const std::string err = readFile(dir + "/err.txt");
        const std::string added = err.substr(before.size());
        const auto bad = linesWith(added, "keeping the running configuration");
        ASSERT_EQ(bad.size(), 1u) << added;
        EXPECT_NE(bad[0].find("warn: config " + config +
                              ":2: unknown key 'camera.widht'; keeping "
                              "the running configuration"),
                  std::string::npos)
            << bad[0];
        // Nothing else was said about the reload: no stage restarted.
        EXPECT_TRUE(linesWith(added, "reloaded").empty()) << added;
        EXPECT_TRUE(linesWith(added, "camera ").empty()) << added;
    }

    // 4. A file that parses but names a camera that cannot be: refused as a whole.
    writeFile(config, "[camera]\nuri = \"webcam\"\n[log]\nstats_every_s = 0\n");
    mirror.signal(SIGHUP);
    ASSERT_TRUE(waitFor(
        [&] { return number(status(dir + "/second.json"), "config.reload_failures") == 2; }, 60))
        << readFile(dir + "/err.txt");
    {
        const auto bad = linesWith(readFile(dir + "/err.txt"), "keeping the running configuration");
        ASSERT_EQ(bad.size(), 2u);
        EXPECT_NE(bad[1].find("camera.uri: "), std::string::npos) << bad[1];
        EXPECT_NE(bad[1].find("unknown scheme 'webcam'"), std::string::npos) << bad[1];
        EXPECT_EQ(number(status(dir + "/second.json"), "camera.restarts"), 1);
    }

    mirror.signal(SIGTERM);
    EXPECT_EQ(mirror.wait(60), 0) << readFile(dir + "/err.txt");
    const std::string err = readFile(dir + "/err.txt");
    EXPECT_NE(err.find(", camera restarts 1\n"), std::string::npos) << err;
    EXPECT_TRUE(linesWith(err, "error:").empty()) << err;
}

// The display and the avatar are made again on the render thread when their keys change,
// while the camera streams on; a camera change with the renderer running waits for the old
// camera's frames to leave the renderer before freeing it.
TEST(MirrorProcessReload, RestartsTheDisplayAloneAndThenTheCameraUnderIt) {
    const std::string dir = test::scratchDir("mirror_reload_display");
    const std::string config = dir + "/mirror.toml";
    const std::string statusPath = dir + "/status.json";
    auto file = [&](const std::string& uri, const char* background) {
        return "[camera]\nuri = \"file:" + kClip + uri + "\"\n[display]\nuri = \"headless:" + dir +
               "/out\"\nwidth = 160\nheight = 120\nsnapshot_every = 10\ninset = false\n"
               "[avatar]\nbackground = " +
               background +
               "\n[log]\nstats_every_s = 0\n"
               "status = \"" +
               statusPath + "\"\n";
    };
    // The top left pixel of the newest snapshot (the last written: a restarted headless
    // display numbers its snapshots from 0 again): the background.
    auto corner = [&](int channel) {
        std::filesystem::path newest;
        std::filesystem::file_time_type newestTime{};
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator(dir + "/out", ec)) {
            if (entry.path().extension() != ".png") continue;
            const auto t = entry.last_write_time(ec);
            if (!ec && (newest.empty() || t > newestTime)) {
                newest = entry.path();
                newestTime = t;
            }
        }
        if (newest.empty()) return -1;
        auto image = loadRgb(newest.string());
        return image ? image->row(1)[3 + channel] : -1;
    };
    writeFile(config, file("?loop=1", "[1.0, 0.0, 0.0]"));
    test::BackgroundProcess mirror({AM_MIRROR_EXE, "--config", config}, dir + "/out.txt",
                                   dir + "/err.txt");
    ASSERT_TRUE(mirror.started());
    ASSERT_TRUE(waitFor([&] { return number(status(statusPath), "frames.rendered") > 20; }, 120))
        << readFile(dir + "/err.txt");
    EXPECT_GT(corner(0), 240) << "red";

    // The background: display and avatar again, the camera untouched. A headless display
    // starts a new out.y4m, numbering its snapshots from 0 again.
    writeFile(config, file("?loop=1", "[0.0, 0.0, 1.0]"));
    mirror.signal(SIGHUP);
    ASSERT_TRUE(waitFor([&] { return number(status(statusPath), "config.reloads") == 1; }, 60));
    ASSERT_TRUE(waitFor([&] { return corner(2) > 240 && corner(0) < 15; }, 60))
        << "the new background is drawn\n"
        << readFile(dir + "/err.txt");
    {
        const std::string err = readFile(dir + "/err.txt");
        const auto reloaded = linesWith(err, "reloaded:");
        ASSERT_EQ(reloaded.size(), 1u) << err;
        EXPECT_NE(reloaded[0].find("avatar.background changed; restarting display"),
                  std::string::npos)
            << reloaded[0];
        EXPECT_EQ(linesWith(err, "display headless:").size(), 2u) << err;
        EXPECT_EQ(number(status(statusPath), "camera.restarts"), 0);
    }

    // The camera under a running renderer.
    writeFile(config, file("?loop=1&fps=20", "[0.0, 0.0, 1.0]"));
    mirror.signal(SIGHUP);
    ASSERT_TRUE(waitFor([&] { return number(status(statusPath), "camera.restarts") == 1; }, 60))
        << readFile(dir + "/err.txt");
    const double rendered = number(status(statusPath), "frames.rendered");
    ASSERT_TRUE(
        waitFor([&] { return number(status(statusPath), "frames.rendered") > rendered + 5; }, 60))
        << "frames of the new camera are drawn\n"
        << readFile(dir + "/err.txt");
    mirror.signal(SIGTERM);
    EXPECT_EQ(mirror.wait(60), 0) << readFile(dir + "/err.txt");
    const std::string err = readFile(dir + "/err.txt");
    EXPECT_TRUE(linesWith(err, "did not come back").empty()) << "the old camera was freed\n" << err;
    EXPECT_TRUE(linesWith(err, "error:").empty()) << err;
    EXPECT_EQ(linesWith(err, "display headless:").size(), 2u)
        << "the display was not restarted again";
}

// The status file while the mirror runs: every read of it is one whole JSON object (it is
// replaced by rename, never rewritten in place), written at most once a second, with every
// field and numbers that agree with each other; `--status` prints it.
TEST(MirrorProcessStatus, IsWholeJsonOnceASecondAndPrintedByStatus) {
    const std::string dir = test::scratchDir("mirror_status");
    const std::string path = dir + "/run/status.json";
    std::filesystem::create_directories(dir + "/run");
    const std::string config = dir + "/mirror.toml";
    writeFile(config, "[camera]\nuri = \"file:" + kClip + "\"\n[display]\nuri = \"headless:" + dir +
                          "/out\"\nwidth = 320\nheight = 240\nsnapshot_every = 0\n[log]\n"
                          "stats_every_s = 1\nstatus = \"" +
                          path + "\"\n");
    test::BackgroundProcess mirror({AM_MIRROR_EXE, "--config", config}, dir + "/out.txt",
                                   dir + "/err.txt");
    ASSERT_TRUE(mirror.started());
    long reads = 0, torn = 0;
    std::vector<double> written;  // each distinct written_unix_ms seen
    std::vector<ino_t> inodes;
    // Each version seen stays open: a file still open keeps its inode, so a later version
    // cannot be given the same number by the file system (a freed inode is reused).
    std::vector<UniqueFd> versions;
    bool printedWhileRunning = false;
    while (mirror.running()) {
        UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
        struct stat st {};
        if (!fd.isValid() || fstat(fd.get(), &st) != 0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
            continue;
        }
        const std::string text = readAll(fd.get());
        ++reads;
        auto j = app::parseJson(text);
        if (!j || !j->find("written_unix_ms")) {
            ++torn;
            ADD_FAILURE() << "a read that is not the whole file: " << text;
            continue;
        }
        const double t = number(*j, "written_unix_ms");
        if (written.empty() || written.back() != t) {
            written.push_back(t);
            inodes.push_back(st.st_ino);
            versions.push_back(std::move(fd));
        }
        if (!printedWhileRunning && written.size() >= 2) {
            const auto r = test::runProcess({AM_MIRROR_EXE, "--status", "--config", config});
            EXPECT_EQ(r.exitCode, 0) << r.err;
            std::printf("%s", r.out.c_str());
            for (const char* line :
                 {"avatar-mirror ", "state        ", "visitors     ", "fps          in ",
                  "latency ms   p50 / p95 / p99", "  track ", "  capture_to_present ",
                  "frames       captured ", "camera       file:", "config       "})
                EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
            EXPECT_NE(r.out.find("config       " + config + ": reloads 0, failed 0"),
                      std::string::npos)
                << r.out;
            printedWhileRunning = true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_EQ(mirror.wait(10), 0) << readFile(dir + "/err.txt");
    std::printf("%ld reads, %zu distinct writes, 0 torn expected: %ld\n", reads, written.size(),
                torn);
    EXPECT_EQ(torn, 0);
    ASSERT_GE(written.size(), 3u) << "a 6.6 s clip: a status every second";
    EXPECT_TRUE(printedWhileRunning);
    for (size_t i = 1; i < written.size(); ++i) {
        // The main loop writes once at least a second (its monotonic clock) has passed; the
        // wall clock could be stepped, so allow a little.
        EXPECT_GE(written[i] - written[i - 1], 950) << "at most once a second";
        EXPECT_NE(inodes[i], inodes[i - 1]) << "each write is a new file renamed over the old";
    }
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));

    const app::JsonValue s = status(path);
    const auto* version = s.find("version");
    ASSERT_NE(version, nullptr);
    EXPECT_EQ(version->string, mirrorVersion());
    EXPECT_GT(number(s, "pid"), 1);
    EXPECT_GT(number(s, "uptime_s"), 0);
    const std::string state = s.find("state") ? s.find("state")->string : "";
    EXPECT_TRUE(state == "SEARCH" || state == "TRACK" || state == "LOST") << state;
    EXPECT_GE(number(s, "visitors_today"), 1) << "the BU clip's visitor is tracked";
    EXPECT_EQ(number(s, "visitors_total"), number(s, "visitors_today"));
    EXPECT_GT(number(s, "fps.in"), 0);
    EXPECT_GE(number(s, "fps.processed"), 0);
    EXPECT_GE(number(s, "fps.out"), 0);
    EXPECT_EQ(number(s, "latency_window_s"), 60);
    for (const char* stage :
         {"track", "draw", "present", "capture_to_track", "capture_to_present"}) {
        const std::string base = std::string("latency_ms.") + stage;
        const double samples = number(s, (base + ".samples").c_str());
        const double p50 = number(s, (base + ".p50").c_str());
        const double p95 = number(s, (base + ".p95").c_str());
        const double p99 = number(s, (base + ".p99").c_str());
        EXPECT_GT(samples, 0) << stage;
        EXPECT_LE(samples, number(s, "frames.captured")) << stage;
        EXPECT_GE(p50, 0) << stage;
        EXPECT_LE(p50, p95) << stage;
        EXPECT_LE(p95, p99) << stage;
        EXPECT_LT(p99, 16777.3) << stage;
    }
    // Per-stage times are parts of the end-to-end latency.
    EXPECT_LE(number(s, "latency_ms.track.p50"), number(s, "latency_ms.capture_to_track.p99"));
    EXPECT_LE(number(s, "frames.processed"), number(s, "frames.captured"));
    EXPECT_LE(number(s, "frames.rendered"), number(s, "frames.processed"));
    EXPECT_GT(number(s, "frames.rendered"), 0);
    EXPECT_EQ(number(s, "frames.corrupt"), 0);
    EXPECT_EQ(number(s, "camera.restarts"), 0);
    EXPECT_EQ(number(s, "camera.stalls"), 0);
    EXPECT_EQ(number(s, "config.reloads"), 0);
    ASSERT_NE(s.find("camera.uri"), nullptr);
    EXPECT_EQ(s.find("camera.uri")->string, "file:" + kClip);

    // The stats line carries the same percentiles.
    const auto stats = linesWith(readFile(dir + "/err.txt"), "stats: ");
    ASSERT_FALSE(stats.empty());
    EXPECT_NE(stats.back().find("ms p50/p95/p99 over 60 s: track "), std::string::npos)
        << stats.back();
    EXPECT_NE(stats.back().find(", capture-to-present "), std::string::npos) << stats.back();

    // Exited: the file stays, and --status says it is old once it is.
}

// A consumer-paced camera (the synthetic camera's default) stamps frames with the clip's own
// time, which runs ahead of the clock here (a 15 fps scenario delivered as fast as the
// display takes it): latency is counted from the frame's delivery, so capture-to-track is at
// least the tracker's own time and capture-to-present at least the present's, not 0 (or, for
// a clip running behind, seconds).
TEST(MirrorProcessStatus, AConsumerPacedCamerasLatencyStartsAtDelivery) {
    const std::string dir = test::scratchDir("mirror_status_consumer");
    const std::string path = dir + "/status.json";
    writeFile(dir + "/mirror.toml",
              "[camera]\nuri = \"synthetic:" + test::dataPath("synthetic/turns_60s.toml") +
                  "\"\n[display]\nuri = \"headless:" + dir +
                  "/out\"\nsnapshot_every = 0\n[button]\nuri = \"none\"\n[log]\nstatus = \"" +
                  path + "\"\n");
    const auto r =
        test::runProcess({AM_MIRROR_EXE, "--config", dir + "/mirror.toml", "--frames", "60"}, 120);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const app::JsonValue s = status(path);
    const double track = number(s, "latency_ms.track.p50"),
                 toTrack = number(s, "latency_ms.capture_to_track.p50"),
                 present = number(s, "latency_ms.present.p50"),
                 toPresent = number(s, "latency_ms.capture_to_present.p50"),
                 toPresent99 = number(s, "latency_ms.capture_to_present.p99");
    std::printf(
        "p50 ms: track %.2f, capture to track %.2f, present %.2f, capture to present "
        "%.2f (p99 %.2f)\n",
        track, toTrack, present, toPresent, toPresent99);
    EXPECT_GT(track, 0);
    EXPECT_GE(toTrack, track);
    EXPECT_GE(toPresent, present);
    EXPECT_LT(toPresent99, 1000) << "counted from the clip's clock";
}

// A status path that cannot be written is one warning, not one a second, and the mirror
// runs on; --status without a configured file, or with no file there, says so.
TEST(MirrorProcessStatus, AnUnwritablePathIsOneLine) {
    const std::string dir = test::scratchDir("mirror_status_bad");
    const std::string config = dir + "/mirror.toml";
    writeFile(config, "[display]\nuri = \"none\"\n[log]\nstats_every_s = 0\nstatus = \"" + dir +
                          "/missing/status.json\"\n");
    // 90 frames at the clip's 30 fps: three seconds, three attempts.
    const auto r = test::runProcess(
        {AM_MIRROR_EXE, "--config", config, "--camera", "file:" + kClip, "--frames", "90"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto warned = linesWith(r.err, "status ");
    ASSERT_EQ(warned.size(), 1u) << r.err;
    EXPECT_NE(warned[0].find("warn: status " + dir +
                             "/missing/status.json.tmp: cannot write: No "
                             "such file or directory (retrying every second)"),
              std::string::npos)
        << warned[0];

    const auto missing = test::runProcess({AM_MIRROR_EXE, "--status", "--config", config});
    EXPECT_EQ(missing.exitCode, 1);
    EXPECT_EQ(missing.err, "avatar-mirror: status " + dir +
                               "/missing/status.json: cannot open: No "
                               "such file or directory (is avatar-mirror running?)\n");
    EXPECT_TRUE(missing.out.empty());

    writeFile(config, "[log]\nlevel = \"info\"\n");
    const auto unset = test::runProcess({AM_MIRROR_EXE, "--status", "--config", config});
    EXPECT_EQ(unset.exitCode, 2);
    EXPECT_EQ(unset.err,
              "avatar-mirror: no status file: [log] status is not set in " + config + "\n");
}

}  // namespace
}  // namespace am
