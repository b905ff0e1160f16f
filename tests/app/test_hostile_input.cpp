// The avatar-mirror process against a hostile probe (issue 18, item 7): signals that mean
// nothing here, outputs that are inputs or other outputs, closed standard descriptors.
// Each run is a few seconds on a small generated clip; nothing depends on the machine's
// speed.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "done_line.h"
#include "process.h"
#include "test_data.h"

namespace am {
namespace {

constexpr int kW = 64, kH = 48;
constexpr size_t kCsvColumns = 9 + 2 * 17;

using test::readFile;
using test::waitFor;

void writeFile(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

// A small grey y4m clip with a moving bar, `frames` frames of kW x kH.
std::string writeClip(const std::string& dir, int frames) {
    const std::string path = dir + "/clip.y4m";
    std::ofstream out(path, std::ios::binary);
    out << "YUV4MPEG2 W" << kW << " H" << kH << " F30:1 Ip A1:1 C420jpeg\n";
    for (int f = 0; f < frames; ++f) {
        std::string luma(static_cast<size_t>(kW) * kH, '\x60');
        for (int y = 0; y < kH; ++y) luma[static_cast<size_t>(y * kW + f % kW)] = '\xe0';
        out << "FRAME\n" << luma << std::string(static_cast<size_t>(kW * kH / 2), '\x80');
    }
    return path;
}

std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
}

// Every row of a track CSV whole: the header first, then rows of the documented column
// count, the file ending with a newline. Returns the number of rows, -1 when torn.
long wholeCsvRows(const std::string& path) {
    const std::string text = readFile(path);
    if (text.empty() || text.back() != '\n') return -1;
    const auto rows = lines(text);
    if (rows.empty() || rows[0].rfind("frame,t_us,state,", 0) != 0) return -1;
    for (size_t i = 1; i < rows.size(); ++i) {
        size_t commas = 0;
        for (const char c : rows[i]) commas += c == ',';
        if (commas + 1 != kCsvColumns || rows[i].find("avatar-mirror") != std::string::npos)
            return -1;
    }
    return static_cast<long>(rows.size()) - 1;
}

// Signals without a meaning for the mirror (by default each ends a process) are ignored:
// the run goes on, and SIGTERM then ends it with every output whole and as counted.
TEST(MirrorProcessHostile, SignalsWithoutAMeaningAreIgnoredAndOutputsStayWhole) {
    const std::string dir = test::scratchDir("hostile_signals");
    const std::string clip = writeClip(dir, 30);
    writeFile(dir + "/c.toml",
              "[display]\nwidth = 64\nheight = 48\nsnapshot_every = 0\n"
              "[log]\nstats_every_s = 0\n");
    const std::string csv = dir + "/track.csv";
    test::BackgroundProcess mirror(
        {AM_MIRROR_EXE, "--config", dir + "/c.toml", "--camera", "file:" + clip + "?loop=1",
         "--display", "headless:" + dir + "/out", "--button", "none", "--track-csv", csv},
        dir + "/out.txt", dir + "/err.txt");
    ASSERT_TRUE(mirror.started());
    ASSERT_TRUE(waitFor([&] { return lines(readFile(csv)).size() > 5; }, 60))
        << readFile(dir + "/err.txt");
    for (const int sig :
         {SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGIO, SIGPWR, SIGRTMIN, SIGRTMAX}) {
        mirror.signal(sig);
        std::this_thread::sleep_for(std::chrono::milliseconds(30));
        EXPECT_TRUE(mirror.running()) << "ended by signal " << sig;
    }
    const size_t rowsBefore = lines(readFile(csv)).size();
    ASSERT_TRUE(waitFor([&] { return lines(readFile(csv)).size() > rowsBefore + 3; }, 30))
        << "still tracking after the signals";
    mirror.signal(SIGTERM);
    ASSERT_EQ(mirror.wait(20), 0) << readFile(dir + "/err.txt");

    const std::string log = readFile(dir + "/err.txt");
    const long processed = test::doneCount(log, "processed"),
               rendered = test::doneCount(log, "rendered");
    ASSERT_GT(processed, 5) << log;
    EXPECT_EQ(wholeCsvRows(csv), processed) << "one whole row per processed frame";
    const std::string video = dir + "/out/out.y4m";
    const std::string header = lines(readFile(video)).front();
    const size_t frameBytes = 6 + static_cast<size_t>(kW) * kH * 3 / 2;
    const size_t body = std::filesystem::file_size(video) - header.size() - 1;
    EXPECT_EQ(body % frameBytes, 0u) << "out.y4m ends on a frame boundary";
    EXPECT_EQ(static_cast<long>(body / frameBytes), rendered);
}

// Even a SIGKILL, which nothing can handle, leaves the track CSV whole: it is flushed a
// whole row at a time (through a 4 KiB stdio buffer alone it would end inside a row).
TEST(MirrorProcessHostile, ATrackCsvKilledMidRunHoldsWholeRows) {
    const std::string dir = test::scratchDir("hostile_sigkill");
    const std::string clip = writeClip(dir, 30);
    const std::string csv = dir + "/track.csv";
    test::BackgroundProcess mirror({AM_MIRROR_EXE, "--camera", "file:" + clip + "?loop=1",
                                    "--display", "none", "--button", "none", "--track-csv", csv},
                                   dir + "/out.txt", dir + "/err.txt");
    ASSERT_TRUE(mirror.started());
    ASSERT_TRUE(waitFor([&] { return lines(readFile(csv)).size() > 80; }, 60))
        << readFile(dir + "/err.txt");
    mirror.signal(SIGKILL);
    EXPECT_EQ(mirror.wait(10), -1);
    EXPECT_GE(wholeCsvRows(csv), 80) << "the file ends on a whole row";
}

// An output that is an input, or two outputs that are one file, is refused before anything
// is opened (exit 2, a bad option), and the input is left as it was.
TEST(MirrorProcessHostile, AnOutputThatIsAnInputOrAnotherOutputIsRefused) {
    const std::string dir = test::scratchDir("hostile_same_file");
    const std::string clip = writeClip(dir, 3);
    const std::string clipBytes = readFile(clip);
    std::filesystem::create_symlink(clip, dir + "/link.csv");
    writeFile(dir + "/c.toml", "[log]\nstats_every_s = 0\n");
    writeFile(dir + "/status.toml", "[log]\nstatus = \"" + dir + "/t.csv\"\n");
    const std::string camera = "file:" + clip;
    // A copy: were the check to fail, the fixture itself would be overwritten.
    const std::string scenario = dir + "/still.toml";
    std::filesystem::copy_file(test::dataPath("synthetic/still.toml"), scenario);
    struct Case {
        std::vector<std::string> args;
        std::string expect;
    } cases[] = {
        {{"--camera", camera, "--track-csv", clip},
         "--track-csv " + clip + " is the same file as the camera's clip " + clip +
             ": writing it would destroy an input"},
        {{"--camera", camera, "--track-csv", dir + "/link.csv"},
         "--track-csv " + dir + "/link.csv is the same file as the camera's clip"},
        {{"--config", dir + "/c.toml", "--camera", camera, "--track-csv", dir + "/c.toml"},
         "--track-csv " + dir + "/c.toml is the same file as --config"},
        {{"--camera", "synthetic:" + scenario, "--track-csv", dir + "/t.csv", "--truth-csv",
          dir + "/./sub/../t.csv"},
         "--truth-csv " + dir + "/./sub/../t.csv is the same file as --track-csv " + dir +
             "/t.csv: two writers would mix their output in one file"},
        {{"--camera", "synthetic:" + scenario, "--truth-csv", scenario},
         "--truth-csv " + scenario + " is the same file as the camera's scenario"},
        {{"--camera", camera, "--display", "headless:" + dir, "--track-csv", dir + "/out.y4m"},
         "the display's out.y4m " + dir + "/out.y4m is the same file as --track-csv"},
        {{"--config", dir + "/status.toml", "--camera", camera, "--track-csv", dir + "/t.csv"},
         "[log] status " + dir + "/t.csv is the same file as --track-csv"},
    };
    for (const Case& c : cases) {
        std::vector<std::string> argv{AM_MIRROR_EXE, "--display", "none"};
        argv.insert(argv.end(), c.args.begin(), c.args.end());
        const auto r = test::runProcess(argv, 60);
        EXPECT_EQ(r.exitCode, 2) << c.expect << "\n" << r.err;
        EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
        EXPECT_EQ(r.err.rfind("avatar-mirror: " + c.expect, 0), 0u) << r.err;
    }
    EXPECT_EQ(readFile(clip), clipBytes) << "the clip is untouched";
    EXPECT_FALSE(std::filesystem::exists(dir + "/t.csv"));
    // Different files are still fine.
    const auto r = test::runProcess({AM_MIRROR_EXE, "--camera", camera + "?pace=consumer",
                                     "--display", "none", "--track-csv", dir + "/track.csv"},
                                    60);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(wholeCsvRows(dir + "/track.csv"), 3);
}

// Started with stderr closed (`2>&-`), the mirror's first file would take descriptor 2 and
// its log lines would land in the track CSV; 0-2 are kept open on /dev/null instead.
TEST(MirrorProcessHostile, AClosedStderrDoesNotSendTheLogIntoTheCsv) {
    const std::string dir = test::scratchDir("hostile_closed_stderr");
    const std::string clip = writeClip(dir, 10);
    const std::string csv = dir + "/track.csv";
    const pid_t pid = fork();
    if (pid == 0) {
        const int null = open("/dev/null", O_RDWR);
        dup2(null, 0);
        dup2(null, 1);
        close(null);
        close(2);
        const std::string camera = "file:" + clip + "?pace=consumer";
        execl(AM_MIRROR_EXE, AM_MIRROR_EXE, "--camera", camera.c_str(), "--display", "none",
              "--track-csv", csv.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    ASSERT_GT(pid, 0);
    int status = 0;
    ASSERT_TRUE(waitFor([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 60));
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
    EXPECT_EQ(readFile(csv).find("avatar-mirror"), std::string::npos) << readFile(csv);
    EXPECT_EQ(wholeCsvRows(csv), 10);
}

// What the mirror prints must arrive: --print-config, --help and --version on a full
// device fail with one line.
TEST(MirrorProcessHostile, AFullStdoutIsAFailure) {
    for (const char* option : {"--print-config", "--help", "--version"}) {
        const auto r = test::runProcess(
            {"/bin/sh", "-c",
             std::string("exec '") + AM_MIRROR_EXE + "' " + option + " >/dev/full"},
            20);
        EXPECT_EQ(r.exitCode, 1) << option;
        EXPECT_EQ(r.err, "avatar-mirror: stdout: write failed: No space left on device\n");
    }
}

}  // namespace
}  // namespace am
