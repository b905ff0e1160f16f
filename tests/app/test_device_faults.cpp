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
    if (header.find(" W" + std::to_string(w) + " H" + std::to_string(h) + " ") == std::string::npos)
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
// (the frames of those seconds are tracked, not shown), the display is tried again every
// second with one line for the loss and one per new reason, then it is back and shows
// what follows, appended to the same out.y4m. (Under pace=consumer every frame is shown
// while the display is there, so processed - rendered is what the loss did not show.)
TEST(MirrorProcessFaults, ALostDisplayIsTriedAgainWhileTrackingGoesOn) {
    const std::string dir = test::scratchDir("faults_display_loss");
    writeFile(dir + "/c.toml",
              "[display]\nwidth = 64\nheight = 48\nsamples = 0\nsnapshot_every = 0\n"
              "[log]\nstats_every_s = 0\n");
    const std::string csv = dir + "/track.csv", err = dir + "/err.txt";
    const std::string video = dir + "/out/out.y4m";
    test::BackgroundProcess mirror({AM_MIRROR_EXE, "--config", dir + "/c.toml", "--camera",
                                    "file:" + kClip + "?pace=consumer&loop=1", "--display",
                                    "headless:" + dir + "/out?lose_at=30&return_ms=2500",
                                    "--button", "none", "--track-csv", csv},
                                   dir + "/out.txt", err);
    ASSERT_TRUE(mirror.started());
    test::waitFor([&] { return linesWith(readFile(err), "back after") > 0 || !mirror.running(); },
                  120);
    ASSERT_EQ(linesWith(readFile(err), "back after"), 1) << readFile(err);
    // Shown again: frames after the 30 of before the loss.
    ASSERT_TRUE(test::waitFor(
        [&] { return std::filesystem::exists(video) && y4mFrames(video, 64, 48) > 40; }, 60))
        << readFile(err);
    mirror.signal(SIGTERM);
    ASSERT_EQ(mirror.wait(20), 0) << readFile(err);

    const std::string log = readFile(err);
    const long processed = test::doneCount(log, "processed"),
               rendered = test::doneCount(log, "rendered");
    EXPECT_EQ(linesWith(log,
                        "gone (simulated loss); tracking goes on, trying the display "
                        "again every 1000 ms"),
              1)
        << log;
    EXPECT_EQ(linesWith(log, "not present (simulated loss)"), 1) << "once per reason: " << log;
    EXPECT_EQ(linesWith(log, "back after"), 1) << log;
    EXPECT_EQ(test::doneCount(log, "losses"), 1) << log;
    EXPECT_EQ(linesWith(readFile(csv), ",") - 1, processed) << "one row per processed frame";
    EXPECT_GT(rendered, 40) << log;
    EXPECT_GE(processed - rendered, 5) << "frames tracked while the display was away: " << log;
    EXPECT_EQ(y4mFrames(video, 64, 48), rendered);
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
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0)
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
        const auto r = test::runProcess(
            {AM_MIRROR_EXE, "--camera", "file:" + kClip, "--display", uri, "--frames", "1"}, 60);
        EXPECT_EQ(r.exitCode, 2) << uri << ": " << r.err;
        EXPECT_EQ(linesWith(r.err, "display"), 1) << uri << ": " << r.err;
    }
}

}  // namespace
}  // namespace am
