// The whole program on clips from a renderer that is not the project's (tests/data/
// independent_clips: real face photos on a face mesh over real backgrounds, exact pose
// truth), end to end as a user runs it: avatar-mirror, then avatar-tool eval, relative (first
// frames aligned) and absolute. The bounds hold today's figures with a margin (the issue's
// targets, 2 deg relative and 3 absolute per angle, are not all met yet: docs/accuracy.md);
// they catch a start or a re-registration that regresses.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>

#include "eval_output.h"
#include "process.h"
#include "test_data.h"

namespace am {
namespace {

struct ClipBounds {
    const char* name;
    long maxFirstTrackFrame;
    double minTrackShare;
    double relYaw, relPitch, relRoll;  // MAE bounds, degrees
    double absYaw, absPitch, absRoll;
};

// The first frame the track calls TRACK (-1: none).
long firstTrackFrame(const std::string& csv) {
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
        const size_t a = line.find(','), b = line.find(',', a + 1);
        if (line.compare(b + 1, 5, "TRACK") == 0) return std::stol(line.substr(0, a));
    }
    return -1;
}

// The clip's name, not its bytes, in the test's name and messages.
void PrintTo(const ClipBounds& c, std::ostream* os) {
    *os << c.name;
}

class IndependentClip : public ::testing::TestWithParam<ClipBounds> {};

TEST_P(IndependentClip, TracksWithinTheBounds) {
    const ClipBounds& c = GetParam();
    const std::string dir = test::scratchDir(std::string("independent_") + c.name);
    const std::string csv = dir + "/track.csv";
    const std::string clip = test::dataPath(std::string("independent_clips/") + c.name + ".mp4");
    const std::string truth =
        test::dataPath(std::string("independent_clips/") + c.name + "_truth.csv");
    const auto run =
        test::runProcess({AM_MIRROR_EXE, "--config", test::dataPath("independent_clips/clip.toml"),
                          "--camera", "file:" + clip + "?pace=consumer", "--track-csv", csv},
                         600);
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const long first = firstTrackFrame(csv);
    std::printf("%s: first TRACK at frame %ld\n", c.name, first);
    EXPECT_GE(first, 0);
    EXPECT_LE(first, c.maxFirstTrackFrame);

    for (const bool absolute : {false, true}) {
        std::vector<std::string> args = {AM_TOOL_EXE, "eval", csv, truth};
        if (absolute) args.push_back("--absolute");
        const auto eval = test::runProcess(args, 60);
        ASSERT_EQ(eval.exitCode, 0) << eval.err;
        auto v = test::parseEvalOutput(eval.out);
        std::printf("%s %s: yaw %.2f pitch %.2f roll %.2f deg, tracked %.3f\n", c.name,
                    absolute ? "absolute" : "relative", v["yaw_mae_deg"], v["pitch_mae_deg"],
                    v["roll_mae_deg"], v["track_share"]);
        EXPECT_GE(v["track_share"], c.minTrackShare);
        EXPECT_LE(v["yaw_mae_deg"], absolute ? c.absYaw : c.relYaw);
        EXPECT_LE(v["pitch_mae_deg"], absolute ? c.absPitch : c.relPitch);
        EXPECT_LE(v["roll_mae_deg"], absolute ? c.absRoll : c.relRoll);
    }
}

// Measured (docs/accuracy.md), yaw / pitch / roll: salley 2.57 / 1.23 / 0.98 relative,
// 2.48 / 2.18 / 0.50 absolute; savage 1.32 / 1.45 / 0.63 both ways (it starts frontal); both
// tracked on every frame from the first. shimkus_grey (no colour: found where the video
// moves) 2.99 / 2.34 / 2.83 relative, 3.40 / 2.15 / 2.85 absolute, first TRACK at frame 9,
// 92 % tracked (lost at the far turn and found again). The bounds are those + 25 %, the
// grey clip's share the 90 %.
INSTANTIATE_TEST_SUITE_P(
    MirrorProcess, IndependentClip,
    ::testing::Values(ClipBounds{"salley", 10, 0.97, 3.2, 1.55, 1.25, 3.1, 2.75, 0.65},
                      ClipBounds{"savage", 10, 0.97, 1.65, 1.8, 0.8, 1.65, 1.8, 0.8},
                      ClipBounds{"shimkus_grey", 12, 0.9, 3.75, 2.95, 3.55, 4.25, 2.7, 3.6}),
    [](const auto& p) { return std::string(p.param.name); });

// The pose must not depend on the frame rate: the clip fed at half its rate (skip=1, every
// other frame, as a Pi under load or a long exposure gives) against the full-rate track at the
// same frames. The target is 2 deg MAE per angle; measured, yaw / pitch / roll: salley
// 1.69 / 0.78 / 0.39, savage 0.65 / 0.27 / 0.18. The bounds are those + 25 %.
struct RateBounds {
    const char* name;
    double yaw, pitch, roll;
};

void PrintTo(const RateBounds& c, std::ostream* os) {
    *os << c.name;
}

// The rows of a track's even frames, renumbered 0, 1, 2, ...: the frames a half-rate run sees.
void writeEvenFrames(const std::string& from, const std::string& to) {
    std::ifstream in(from);
    std::ofstream out(to);
    std::string line;
    std::getline(in, line);
    out << line << "\n";
    while (std::getline(in, line)) {
        const size_t comma = line.find(',');
        const long frame = std::stol(line.substr(0, comma));
        if (frame % 2 == 0) out << frame / 2 << line.substr(comma) << "\n";
    }
}

class HalfRateClip : public ::testing::TestWithParam<RateBounds> {};

TEST_P(HalfRateClip, GivesTheFullRatePose) {
    const RateBounds& c = GetParam();
    const std::string dir = test::scratchDir(std::string("half_rate_") + c.name);
    const std::string clip = test::dataPath(std::string("independent_clips/") + c.name + ".mp4");
    for (const char* skip : {"0", "1"}) {
        const auto run = test::runProcess(
            {AM_MIRROR_EXE, "--config", test::dataPath("independent_clips/clip.toml"), "--camera",
             "file:" + clip + "?pace=consumer&skip=" + skip, "--track-csv",
             dir + "/skip" + skip + ".csv"},
            600);
        ASSERT_EQ(run.exitCode, 0) << run.err;
    }
    writeEvenFrames(dir + "/skip0.csv", dir + "/full_rate_even.csv");
    const auto eval = test::runProcess(
        {AM_TOOL_EXE, "eval", dir + "/skip1.csv", dir + "/full_rate_even.csv", "--absolute"}, 60);
    ASSERT_EQ(eval.exitCode, 0) << eval.err;
    auto v = test::parseEvalOutput(eval.out);
    std::printf(
        "%s at half rate against full rate: yaw %.2f pitch %.2f roll %.2f deg, %.0f frames\n",
        c.name, v["yaw_mae_deg"], v["pitch_mae_deg"], v["roll_mae_deg"], v["frames_compared"]);
    EXPECT_GE(v["frames_compared"], 170);  // of 180
    EXPECT_LE(v["yaw_mae_deg"], c.yaw);
    EXPECT_LE(v["pitch_mae_deg"], c.pitch);
    EXPECT_LE(v["roll_mae_deg"], c.roll);
}

INSTANTIATE_TEST_SUITE_P(MirrorProcess, HalfRateClip,
                         ::testing::Values(RateBounds{"salley", 2.1, 0.98, 0.49},
                                           RateBounds{"savage", 0.83, 0.34, 0.23}),
                         [](const auto& p) { return std::string(p.param.name); });

// A face no asset was trained on, found by a detector whose eigenfaces are weaker than the
// shipped ones: the synthetic nods scenario with the basis held out from the independent
// clips' people (tests/data/held_out). Its best window on the first frame is the chin (eye
// contrast 0.20, so the eye check lets it through), and the face's window is 44 px wide for
// a face 75 px wide. The start takes a candidate only where its landmarks settle: the chin's
// fit keeps wandering and is refused, and the face's, fitted again in its own box, grows to
// the face and settles. Measured: yaw 0.36, pitch 0.52, roll 0.16 deg, every frame tracked;
// taking the chin and the window's first fit, as before, gave 6.88 / 11.47 / 4.16.
TEST(MirrorProcessHeldOut, AFaceTheEigenfacesNeverSawIsStartedWhereItsLandmarksSettle) {
    namespace fs = std::filesystem;
    const std::string dir = test::scratchDir("held_out_nods");
    const fs::path assets = fs::path(dir) / "assets";
    fs::create_directories(assets);
    for (const auto& entry : fs::directory_iterator(fs::path(AM_SOURCE_DIR) / "assets"))
        if (entry.path().filename() != "eigenfaces.bin")
            fs::create_symlink(entry.path(), assets / entry.path().filename());
    fs::copy_file(test::dataPath("held_out/eigenfaces_without_clip_people.bin"),
                  assets / "eigenfaces.bin");
    const std::string config = dir + "/held_out.toml";
    std::ofstream(config) << "[assets]\ndir = \"" << assets.string() << "\"\n";
    const auto run =
        test::runProcess({AM_MIRROR_EXE, "--config", config, "--camera",
                          "synthetic:" + test::dataPath("synthetic/nods.toml") + "?pace=consumer",
                          "--display", "none", "--button", "none", "--track-csv",
                          dir + "/track.csv", "--truth-csv", dir + "/truth.csv"},
                         600);
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const auto eval =
        test::runProcess({AM_TOOL_EXE, "eval", dir + "/track.csv", dir + "/truth.csv"}, 60);
    ASSERT_EQ(eval.exitCode, 0) << eval.err;
    auto v = test::parseEvalOutput(eval.out);
    std::printf("held-out basis, nods: yaw %.2f pitch %.2f roll %.2f deg, tracked %.3f\n",
                v["yaw_mae_deg"], v["pitch_mae_deg"], v["roll_mae_deg"], v["track_share"]);
    EXPECT_EQ(v["frames_lost"], 0);
    EXPECT_GE(v["track_share"], 0.99);
    EXPECT_LE(v["yaw_mae_deg"], 1.0);
    EXPECT_LE(v["pitch_mae_deg"], 1.0);
    EXPECT_LE(v["roll_mae_deg"], 1.0);
}

}  // namespace
}  // namespace am
