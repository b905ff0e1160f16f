// Devices that misbehave downstream of the camera, end to end: a display too slow for the
// camera's timeout (under pace=consumer it holds the camera's frames), and a display that
// goes away and comes back, through the headless display's fault parameters
// (present_ms, lose_at, return_ms; hal/src/headless/headless_display.cpp).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "done_line.h"
#include "process.h"
#include "test_data.h"

namespace am {
namespace {

const std::string kClip = test::dataPath("bu_ssm9/ssm9.mpg");
constexpr long kClipFrames = 199;

std::string writeFile(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
    return path;
}

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Lines of `log` holding `what`.
long linesWith(const std::string& log, const std::string& what) {
    long n = 0;
    std::istringstream in(log);
    for (std::string line; std::getline(in, line);) n += line.find(what) != std::string::npos;
    return n;
}

// Whole frames in a headless display's out.y4m (-1 when it does not end on a frame).
long y4mFrames(const std::string& path, int w, int h) {
    std::ifstream in(path, std::ios::binary);
    std::string header;
    std::getline(in, header);
    if (header.find(" W" + std::to_string(w) + " H" + std::to_string(h) + " ") ==
        std::string::npos)
        return -1;
    const auto size = std::filesystem::file_size(path);
    const size_t frame = 6 + static_cast<size_t>(w) * h * 3 / 2;
    if ((size - header.size() - 1) % frame != 0) return -1;
    return static_cast<long>((size - header.size() - 1) / frame);
}

// A renderer slower than camera.timeout_ms holds the frames of a camera paced by its
// consumer (the result ring keeps one until the renderer takes it): the camera waits for
// them, which is no stall, so it is never restarted and every frame is shown. (Before, each
// wait was logged as "no frame for N ms, restarting" and counted as a stall.)
TEST(MirrorProcessFaults, ASlowRendererIsNotACameraStall) {
    const std::string dir = test::scratchDir("faults_slow_render");
    writeFile(dir + "/c.toml",
              "[camera]\ntimeout_ms = 100\nrestart_delay_ms = 100\n"
              "[display]\nwidth = 64\nheight = 48\nsamples = 0\nsnapshot_every = 0\n"
              "[log]\nstats_every_s = 0\n");
    const auto r = test::runProcess(
        {AM_MIRROR_EXE, "--config", dir + "/c.toml", "--camera", "file:" + kClip + "?pace=consumer",
         "--display", "headless:" + dir + "/out?present_ms=250", "--button", "none", "--frames",
         "8"},
        120);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(linesWith(r.err, "no frame for"), 0) << r.err;
    EXPECT_EQ(test::doneCount(r.err, "stalls"), 0) << r.err;
    EXPECT_EQ(test::doneCount(r.err, "restarts"), 0) << r.err;
    EXPECT_EQ(test::doneCount(r.err, "processed"), 8) << r.err;
    EXPECT_EQ(test::doneCount(r.err, "dropped"), 0) << r.err;
}

// The display goes away at its 30th frame and refuses to start for 2.5 s: tracking goes on
// (every frame of the clip is processed), the display is tried again every second with one
// line for the loss and one per new reason, then it is back and shows the rest, appended
// to the same out.y4m.
TEST(MirrorProcessFaults, ALostDisplayIsTriedAgainWhileTrackingGoesOn) {
    const std::string dir = test::scratchDir("faults_display_loss");
    writeFile(dir + "/c.toml",
              "[display]\nwidth = 64\nheight = 48\nsamples = 0\nsnapshot_every = 0\n"
              "[log]\nstats_every_s = 0\n");
    const std::string csv = dir + "/track.csv";
    // Realtime pace (6.6 s of clip) so that the display is back before the clip ends.
    const auto r = test::runProcess(
        {AM_MIRROR_EXE, "--config", dir + "/c.toml", "--camera", "file:" + kClip + "?pace=realtime",
         "--display", "headless:" + dir + "/out?lose_at=30&return_ms=2500", "--button", "none",
         "--track-csv", csv},
        120);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const long captured = test::doneCount(r.err, "captured"),
               processed = test::doneCount(r.err, "processed"),
               rendered = test::doneCount(r.err, "rendered");
    EXPECT_EQ(captured, kClipFrames) << r.err;
    EXPECT_EQ(processed + test::doneCount(r.err, "dropped"), captured) << r.err;
    EXPECT_GT(processed, kClipFrames / 2) << "tracking went on: " << r.err;
    EXPECT_EQ(linesWith(readFile(csv), ",") - 1, processed) << "one row per processed frame";
    EXPECT_EQ(linesWith(r.err, "gone (simulated loss); tracking goes on, trying the display "
                               "again every 1000 ms"), 1) << r.err;
    EXPECT_EQ(linesWith(r.err, "not present (simulated loss)"), 1) << "once per reason: " << r.err;
    EXPECT_EQ(linesWith(r.err, "back after"), 1) << r.err;
    EXPECT_EQ(test::doneCount(r.err, "losses"), 1) << r.err;
    // 30 before the loss, more after its return, none of the ~2 s in between.
    EXPECT_GT(rendered, 30 + 20) << r.err;
    EXPECT_LT(rendered, processed - 30) << r.err;
    EXPECT_EQ(y4mFrames(dir + "/out/out.y4m", 64, 48), rendered);
}

// SIGTERM while the display is away (and never returns) ends the process at once, exit 0.
TEST(MirrorProcessFaults, SigtermWhileTheDisplayIsAwayEndsWithinASecond) {
    const std::string dir = test::scratchDir("faults_display_term");
    writeFile(dir + "/c.toml",
              "[display]\nwidth = 64\nheight = 48\nsamples = 0\nsnapshot_every = 0\n"
              "[log]\nstats_every_s = 0\n");
    test::BackgroundProcess mirror(
        {AM_MIRROR_EXE, "--config", dir + "/c.toml", "--camera", "file:" + kClip + "?loop=1",
         "--display", "headless:" + dir + "/out?lose_at=5&return_ms=600000", "--button", "none"},
        dir + "/out.txt", dir + "/err.txt");
    ASSERT_TRUE(mirror.started());
    // Lost, and at least one retry refused.
    ASSERT_TRUE(test::waitFor(
        [&] { return linesWith(readFile(dir + "/err.txt"), "not present (simulated loss)") > 0; },
        60))
        << readFile(dir + "/err.txt");
    const auto t0 = std::chrono::steady_clock::now();
    mirror.signal(SIGTERM);
    const int code = mirror.wait(10);
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
    const std::string log = readFile(dir + "/err.txt");
    ASSERT_EQ(code, 0) << log;
    EXPECT_LT(ms, 1000) << log;
    EXPECT_GT(test::doneCount(log, "processed"), 5) << "tracking went on: " << log;
    EXPECT_EQ(test::doneCount(log, "losses"), 1) << log;
}

// present_ms, lose_at and return_ms are checked like any URI parameter.
TEST(MirrorProcessFaults, BadDisplayFaultParametersAreAUsageError) {
    for (const std::string uri : {"headless:/tmp/x?present_ms=-1", "headless:/tmp/x?lose_at=a",
                                  "headless:/tmp/x?return_ms=99999999", "headless:/tmp/x?lose=1"}) {
        const auto r = test::runProcess({AM_MIRROR_EXE, "--camera", "file:" + kClip, "--display",
                                         uri, "--frames", "1"},
                                        60);
        EXPECT_EQ(r.exitCode, 2) << uri << ": " << r.err;
        EXPECT_EQ(linesWith(r.err, "display"), 1) << uri << ": " << r.err;
    }
}

}  // namespace
}  // namespace am
