// avatar-tool eval, run as a user runs it, on small track/truth files whose errors are
// known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/image_io.h"
#include "eval_output.h"
#include "process.h"
#include "test_data.h"

namespace am::test {
namespace {

std::string header() {
    std::string h = "frame,t_us,state,yaw_deg,pitch_deg,roll_deg,tx_mm,ty_mm,tz_mm";
    for (std::string_view n : kFeatureNames)
        h += "," + std::string(n) + "_x," + std::string(n) + "_y";
    return h;
}

struct Row {
    long frame;
    const char* state;
    double yaw, pitch, roll, tz;
    double eyeDx = 0;  // every feature point's x offset (the outer eyes stay 60 px apart)
};

std::string csv(const std::vector<Row>& rows) {
    std::ostringstream out;
    out << header() << "\n";
    for (const Row& r : rows) {
        out << r.frame << "," << r.frame * 33333 << "," << r.state;
        const bool pose = std::string(r.state) == "TRACK";
        if (pose)
            out << "," << r.yaw << "," << r.pitch << "," << r.roll << ",0,0," << r.tz;
        else
            out << ",,,,,,";
        for (int k = 0; k < kFeatureCount; ++k) {
            // Outer eye corners at x 100 and 160 in the truth; the rest anywhere.
            const double x = k == static_cast<int>(Feature::REyeOuter)   ? 100
                             : k == static_cast<int>(Feature::LEyeOuter) ? 160
                                                                         : 120 + k;
            if (pose)
                out << "," << x + r.eyeDx << "," << 90;
            else
                out << ",,";
        }
        out << "\n";
    }
    return out.str();
}

std::string write(const std::string& dir, const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    return path;
}

TEST(ToolEval, PoolsAbsoluteErrorsAfterZeroingTheFirstFrame) {
    const std::string dir = scratchDir("tool-eval-pool");
    // Truth turns 0..30 deg; the estimate starts 5 deg off (zeroed away), overshoots by 2
    // on one frame, misses one (LOST) and has every point 3 px to the right.
    const std::string truth = write(dir, "truth.csv",
                                    csv({{0, "TRACK", 0, 0, 0, 600},
                                         {1, "TRACK", 10, 0, 0, 600},
                                         {2, "TRACK", 20, 0, 0, 600},
                                         {3, "TRACK", 30, 0, 0, 610},
                                         {4, "TRACK", 30, 0, 0, 610},
                                         {5, "SEARCH", 0, 0, 0, 0}}));
    const std::string track = write(dir, "track.csv",
                                    csv({{0, "TRACK", 5, 0, 0, 500, 3},
                                         {1, "TRACK", 15, 0, 0, 500, 3},
                                         {2, "TRACK", 27, 0, 0, 500, 3},
                                         {3, "LOST", 0, 0, 0, 0},
                                         {4, "TRACK", 35, 0, 0, 504, 3},
                                         {5, "SEARCH", 0, 0, 0, 0}}));
    const std::string plot = dir + "/plot.png";
    const ProcessResult r = runProcess({AM_TOOL_EXE, "eval", track, truth, "--plot", plot});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    auto v = parseEvalOutput(r.out);
    EXPECT_EQ(v["frames_truth"], 6);
    EXPECT_EQ(v["frames_in_view"], 5);
    EXPECT_EQ(v["frames_compared"], 4);
    EXPECT_EQ(v["frames_lost"], 1);
    EXPECT_NEAR(v["track_share"], 0.8, 1e-4);
    EXPECT_NEAR(v["yaw_mae_deg"], 0.5, 1e-3);  // errors 0, 0, 2, 0
    EXPECT_NEAR(v["yaw_max_deg"], 2.0, 1e-3);
    EXPECT_NEAR(v["pitch_mae_deg"], 0.0, 1e-3);
    EXPECT_NEAR(v["roll_mae_deg"], 0.0, 1e-3);
    EXPECT_NEAR(v["tz_mae_mm"], 1.5, 1e-2);  // relative depth: 0, 0, 0, |4 - 10|
    EXPECT_EQ(v["point_samples"], 4 * kFeatureCount);
    EXPECT_NEAR(v["point_mean_px"], 3.0, 1e-3);
    EXPECT_NEAR(v["point_nme"], 3.0 / 60.0, 1e-4);

    auto png = loadRgb(plot);
    ASSERT_TRUE(png) << png.error();
    EXPECT_EQ(png->width, 720);
    EXPECT_EQ(png->height, 3 * 180 + 24);
    int truthInk = 0, estimateInk = 0;
    for (int y = 0; y < png->height; ++y)
        for (int x = 0; x < png->width; ++x) {
            const uint8_t* p = png->row(y) + 3 * x;
            truthInk += p[0] == 30 && p[1] == 100 && p[2] == 220;
            estimateInk += p[0] == 220 && p[1] == 60 && p[2] == 30;
        }
    EXPECT_GT(truthInk, 500);
    EXPECT_GT(estimateInk, 300);
}

// --absolute compares the angles as they are: the same estimate, 5 deg off from the start,
// scores that offset on every frame instead of having it zeroed away.
TEST(ToolEval, AbsoluteModeCountsAStartingOffset) {
    const std::string dir = scratchDir("tool-eval-absolute");
    const std::string truth = write(dir, "truth.csv",
                                    csv({{0, "TRACK", 20, 0, 0, 600},
                                         {1, "TRACK", 25, 0, 0, 600},
                                         {2, "TRACK", 30, 4, 0, 600}}));
    const std::string track = write(dir, "track.csv",
                                    csv({{0, "TRACK", 15, 0, 0, 600},
                                         {1, "TRACK", 20, 0, 0, 600},
                                         {2, "TRACK", 25, 4, 0, 600}}));
    const ProcessResult rel = runProcess({AM_TOOL_EXE, "eval", track, truth});
    ASSERT_EQ(rel.exitCode, 0) << rel.err;
    EXPECT_NEAR(parseEvalOutput(rel.out)["yaw_mae_deg"], 0.0,
                0.01);  // relative rotations, not angle sums
    const ProcessResult abs = runProcess({AM_TOOL_EXE, "eval", track, truth, "--absolute"});
    ASSERT_EQ(abs.exitCode, 0) << abs.err;
    auto v = parseEvalOutput(abs.out);
    EXPECT_NEAR(v["yaw_mae_deg"], 5.0, 1e-3);
    EXPECT_NEAR(v["pitch_mae_deg"], 0.0, 1e-3);
    EXPECT_EQ(v["frames_compared"], 3);
}

// A track with no frame in TRACK where the truth has the face is no result: 0.000
// everywhere would read as a perfect one.
TEST(ToolEval, NothingToCompareIsAnErrorNotAPerfectScore) {
    const std::string dir = scratchDir("tool-eval-nothing");
    const std::string truth =
        write(dir, "truth.csv", csv({{0, "TRACK", 0, 0, 0, 600}, {1, "TRACK", 5, 0, 0, 600}}));
    const std::string track =
        write(dir, "track.csv", csv({{0, "SEARCH", 0, 0, 0, 0}, {1, "LOST", 0, 0, 0, 0}}));
    const std::string empty = write(dir, "empty.csv", header() + "\n");
    const std::string disjoint =
        write(dir, "disjoint.csv", csv({{7, "TRACK", 0, 0, 0, 600}, {8, "TRACK", 5, 0, 0, 600}}));
    for (const std::string& t : {track, empty, disjoint}) {
        const ProcessResult r = runProcess({AM_TOOL_EXE, "eval", t, truth});
        EXPECT_EQ(r.exitCode, 1) << r.out;
        EXPECT_NE(r.err.find("nothing to compare"), std::string::npos) << r.err;
        EXPECT_EQ(r.out, "");
    }
    // A truth without the face in view (a header alone here) has nothing to compare either.
    const ProcessResult r = runProcess({AM_TOOL_EXE, "eval", track, empty});
    EXPECT_EQ(r.exitCode, 1) << r.out;
    EXPECT_NE(r.err.find("no frame has the face in view"), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "");
}

// A device or a folder given as a CSV is refused at once, never read (/dev/zero has no
// end).
TEST(ToolEval, DevicesAndFoldersAreRefusedNotRead) {
    const std::string dir = scratchDir("tool-eval-devices");
    const std::string good = write(dir, "good.csv", csv({{0, "TRACK", 0, 0, 0, 600}}));
    const std::pair<std::string, std::string> cases[] = {
        {"/dev/zero", "/dev/zero: not a regular file (a character device)"},
        {"/dev/urandom", "/dev/urandom: not a regular file (a character device)"},
        {dir, dir + ": not a regular file (a directory)"},
    };
    for (const auto& [path, expect] : cases) {
        for (const auto& args : {std::vector<std::string>{AM_TOOL_EXE, "eval", path, good},
                                 std::vector<std::string>{AM_TOOL_EXE, "eval", good, path}}) {
            const ProcessResult r = runProcess(args, 20);
            EXPECT_EQ(r.exitCode, 1) << path;
            EXPECT_EQ(r.err, "avatar-tool eval: " + expect + "\n");
        }
    }
}

// Output that did not arrive is a failure: stdout on a full device, or the plot.
TEST(ToolEval, AFullDeviceForTheReportOrThePlotIsAFailure) {
    const std::string dir = scratchDir("tool-eval-full");
    const std::string truth =
        write(dir, "truth.csv", csv({{0, "TRACK", 0, 0, 0, 600}, {1, "TRACK", 5, 0, 0, 600}}));
    ProcessResult r = runProcess({"/bin/sh", "-c",
                                  std::string("exec '") + AM_TOOL_EXE + "' eval '" + truth + "' '" +
                                      truth + "' >/dev/full"});
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(r.err, "avatar-tool eval: stdout: write failed: No space left on device\n");
    r = runProcess({AM_TOOL_EXE, "eval", truth, truth, "--plot", "/dev/full"});
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(r.err, "avatar-tool eval: /dev/full: cannot write PNG: No space left on device\n");
}

TEST(ToolEval, CombinedRotationsAreComparedAsRotationsNotAngleSums) {
    const std::string dir = scratchDir("tool-eval-combined");
    // The same poses in both files: zero error whatever the reference pose.
    std::vector<Row> rows;
    for (long f = 0; f < 30; ++f)
        rows.push_back({f, "TRACK", 10 + 30 * std::sin(f * 0.2), 20 * std::sin(f * 0.3),
                        -8 + 10 * std::cos(f * 0.1), 600});
    const std::string truth = write(dir, "truth.csv", csv(rows));
    const std::string track = write(dir, "track.csv", csv(rows));
    const ProcessResult r = runProcess({AM_TOOL_EXE, "eval", track, truth});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    auto v = parseEvalOutput(r.out);
    EXPECT_LT(v["mean_mae_deg"], 1e-3);
    EXPECT_EQ(v["frames_compared"], 30);
}

TEST(ToolEval, BadFilesGiveOneLineNamingTheFileAndLine) {
    const std::string dir = scratchDir("tool-eval-bad");
    const std::string good = write(dir, "good.csv", csv({{0, "TRACK", 0, 0, 0, 600}}));
    std::string text = csv({{0, "TRACK", 0, 0, 0, 600}});
    const std::string badHeader =
        write(dir, "header.csv", "frame,t_us,state,yaw" + text.substr(text.find(',', 20)));
    const std::string badState =
        write(dir, "state.csv",
              header() + "\n0,0,TRAKC" + std::string(6 + 2 * kFeatureCount, ',') + "\n");
    const std::string shortRow = write(dir, "short.csv", header() + "\n0,0,SEARCH,,\n");
    struct Case {
        std::vector<std::string> args;
        std::string error;
    } cases[] = {
        {{"eval", dir + "/missing.csv", good},
         "avatar-tool eval: " + dir + "/missing.csv: cannot open: No such file or directory\n"},
        {{"eval", badHeader, good},
         "avatar-tool eval: " + badHeader +
             ":1: column 4 is 'yaw', expected 'yaw_deg' (the "
             "--track-csv columns)\n"},
        {{"eval", badState, good},
         "avatar-tool eval: " + badState + ":2: state 'TRAKC' is not SEARCH, TRACK or LOST\n"},
        {{"eval", shortRow, good},
         "avatar-tool eval: " + shortRow + ":2: 5 columns, expected " +
             std::to_string(9 + 2 * kFeatureCount) + "\n"},
        {{"eval", good},
         "avatar-tool eval: usage: eval TRACK.csv TRUTH.csv [--absolute] [--plot FILE.png]\n"},
    };
    for (const Case& c : cases) {
        std::vector<std::string> argv{AM_TOOL_EXE};
        argv.insert(argv.end(), c.args.begin(), c.args.end());
        const ProcessResult r = runProcess(argv);
        EXPECT_NE(r.exitCode, 0);
        EXPECT_EQ(r.err, c.error);
    }
}

}  // namespace
}  // namespace am::test
