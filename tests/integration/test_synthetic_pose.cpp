// The head-pose tracker (vision/src/head_pose.h) on the synthetic camera's scenarios
// (tests/data/synthetic), against their exact truth: issue 5's accuracy figures. The
// tracker is started on the first frame from the face box a detector would give (the box
// of the face's landmarks, built from the truth's feature points), so these figures are
// the pose tracker's own; the whole program with its detector is measured by
// MirrorProcess tests and avatar-tool eval.
//
// Errors are computed as avatar-tool eval does: both poses relative to the first tracked
// frame (relative rotations), absolute errors per Euler angle pooled over the frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/pose.h"
#include "head_pose.h"
#include "pyramid.h"
#include "synthetic_truth.h"

namespace am::test {
namespace {

struct Figures {
    int frames = 0, inView = 0, tracked = 0, lost = 0, inits = 0;
    double mae[3] = {0, 0, 0};
    double firstTenth = 0, lastTenth = 0;  // mean of the three angles' MAE
    std::array<double, 10> tenths{};       // the same over each tenth of the frames
    std::string error;
    double mean() const { return (mae[0] + mae[1] + mae[2]) / 3; }
};

double wrap(double a) {
    return a > 180 ? a - 360 : a < -180 ? a + 360 : a;
}

// boxScale: the starting box scaled about its centre (a detector's box is a few per cent off).
Figures runScenario(const std::string& name, double boxScale = 1.0) {
    Figures fig;
    SyntheticRun run = runSyntheticCamera(name);
    if (!run.error.empty()) return fig.error = run.error, fig;
    const std::vector<GrayImage>& frames = run.frames;
    const std::vector<TruthRow>& truth = run.truth;
    const double focal = run.focalPx;

    vision::HeadPoseParams params;
    params.focalPx = focal;
    vision::HeadPoseTracker head(params);
    vision::PyramidParams pp;
    pp.gradients = true;
    pp.maxLevel = params.levels - 1;
    vision::Pyramid pyr;
    const TruthRow* refTruth = nullptr;
    Pose refEst;
    std::vector<std::array<double, 3>> errors;
    for (size_t i = 0; i < frames.size(); ++i) {
        ++fig.frames;
        if (!truth[i].inView) {
            head.reset();
            continue;
        }
        ++fig.inView;
        if (!pyr.build(frames[i].view(), pp)) return fig.error = "pyramid", fig;
        if (!head.initialised()) {
            // (Re)start as the tracker does after a detection: frontal, from the box.
            vision::Box box = faceBox(truth[i]);
            if (boxScale != 1.0) {
                const int w = static_cast<int>(std::lround(box.w * boxScale));
                const int h = static_cast<int>(std::lround(box.h * boxScale));
                box = vision::Box{box.x + (box.w - w) / 2, box.y + (box.h - h) / 2, w, h};
            }
            if (!head.init(pyr, box)) continue;
            ++fig.inits;
            if (!refTruth) {
                refTruth = &truth[i];
                refEst = head.pose();
            } else {
                // A restart takes the face as frontal again: compare from here on as if the
                // truth had been restarted too (eval's first-frame zeroing, per segment).
                refTruth = &truth[i];
                refEst = head.pose();
            }
        } else if (!head.track(pyr).tracked) {
            ++fig.lost;
            continue;
        }
        ++fig.tracked;
        const EulerDeg t = Pose{truth[i].pose.R * refTruth->pose.R.transpose(), {}}.euler();
        const EulerDeg e = Pose{head.pose().R * refEst.R.transpose(), {}}.euler();
        if (std::getenv("AM_POSE_TRACE"))
            std::printf("trace %zu truth %.1f %.1f %.1f est %.1f %.1f %.1f\n", i, t.yaw, t.pitch,
                        t.roll, e.yaw, e.pitch, e.roll);
        errors.push_back({std::abs(wrap(e.yaw - t.yaw)), std::abs(wrap(e.pitch - t.pitch)),
                          std::abs(wrap(e.roll - t.roll))});
    }
    if (errors.empty()) return fig.error = "nothing tracked", fig;
    for (const auto& e : errors)
        for (int a = 0; a < 3; ++a)
            fig.mae[a] += e[static_cast<size_t>(a)] / static_cast<double>(errors.size());
    for (size_t i = 0; i < errors.size(); ++i) {
        const size_t k = std::min<size_t>(9, i * 10 / errors.size());
        const size_t begin = k * errors.size() / 10, end = (k + 1) * errors.size() / 10;
        const auto& a = errors[i];
        fig.tenths[k] += (a[0] + a[1] + a[2]) / 3 / static_cast<double>(end - begin);
    }
    fig.firstTenth = fig.tenths.front();
    fig.lastTenth = fig.tenths.back();
    std::printf(
        "%s (box x%.2f): %d frames, %d in view, %d tracked, %d lost, %d starts; MAE yaw %.2f pitch "
        "%.2f roll %.2f deg (mean %.2f); first/last tenth %.2f/%.2f deg\n",
        name.c_str(), boxScale, fig.frames, fig.inView, fig.tracked, fig.lost, fig.inits,
        fig.mae[0], fig.mae[1], fig.mae[2], fig.mean(), fig.firstTenth, fig.lastTenth);
    return fig;
}

// Issue 5's targets: MAE below 1.5 deg per angle over +-45 deg yaw, below 2.5 deg with a
// lighting change, no drift over 60 s. Where a target is not met the bound is the measured
// figure + about 25 %, and the comment says so. Measured (yaw/pitch/roll): slow_turns
// 0.78/0.43/0.43, fast_turns 0.46/0.50/0.18, nods 0.28/0.49/0.09, lighting 0.36/0.48/0.14,
// turns_60s 1.45/1.02/1.10 with each tenth 1.19..1.20. The frontal key frame corrects
// within 20 deg of frontal, at most 2 deg a frame: with a wider basin (25 deg) the real BU
// clip's test failed (MirrorProcess.FollowsTheRealVisitorOnTheBuClip).
TEST(SyntheticPose, SlowTurnsOfFortyFiveDegrees) {
    const Figures f = runScenario("slow_turns");
    ASSERT_EQ(f.error, "");
    EXPECT_EQ(f.lost, 0);
    for (double m : f.mae) EXPECT_LT(m, 1.5);
}

// The same turns from starting boxes 3 % smaller and larger: how much the error hangs on
// the exact box. Measured 0.78..2.08 deg of yaw (the 0.97 box 2.08, the 1.03 box 1.53);
// before the oblique points were kept (docs/head-pose.md) it was 2.43..3.20.
TEST(SyntheticPose, SlowTurnsFromBoxesThreePercentOff) {
    double lo = 1e9, hi = 0;
    for (double scale : {0.97, 1.03}) {
        const Figures f = runScenario("slow_turns", scale);
        ASSERT_TRUE(f.error.empty()) << f.error;
        EXPECT_EQ(f.lost, 0) << "box x" << scale;
        lo = std::min(lo, f.mae[0]);
        hi = std::max(hi, f.mae[0]);
    }
    const Figures f = runScenario("slow_turns");
    lo = std::min(lo, f.mae[0]);
    hi = std::max(hi, f.mae[0]);
    std::printf("slow_turns yaw MAE over the three boxes: %.2f..%.2f deg\n", lo, hi);
    EXPECT_LT(hi, 2.6);  // target 1.5 NOT met from the 3 % smaller box: 2.08
    EXPECT_LT(hi - lo, 1.6);
}

TEST(SyntheticPose, FastTurns) {
    const Figures f = runScenario("fast_turns");
    ASSERT_EQ(f.error, "");
    EXPECT_EQ(f.lost, 0);
    for (double m : f.mae) EXPECT_LT(m, 1.5);
}

TEST(SyntheticPose, NodsAndRolls) {
    const Figures f = runScenario("nods");
    ASSERT_EQ(f.error, "");
    EXPECT_EQ(f.lost, 0);
    for (double m : f.mae) EXPECT_LT(m, 1.5);
}

TEST(SyntheticPose, LightingChange) {
    const Figures f = runScenario("lighting");
    ASSERT_EQ(f.error, "");
    EXPECT_EQ(f.lost, 0);
    for (double m : f.mae) EXPECT_LT(m, 2.5);
}

// turns_60s repeats a 6 s path ten times, so each tenth of it shows the same motion: drift
// would show as tenths growing. Measured per tenth (mean of the three angles, deg): 1.19
// in each of the first five, then 1.20, 1.19, 1.19, 1.19, 1.20.
TEST(SyntheticPose, SixtySecondsWithoutDrift) {
    const Figures f = runScenario("turns_60s");
    ASSERT_EQ(f.error, "");
    EXPECT_EQ(f.lost, 0);
    for (double m : f.mae) EXPECT_LT(m, 1.5);  // measured 1.45 / 1.02 / 1.10
    std::printf("turns_60s per tenth:");
    for (double t : f.tenths) std::printf(" %.2f", t);
    std::printf(" deg\n");
    // The drift target: the last tenth no worse than the first. The first starts from the
    // exact pose, so "no worse" is allowed a twentieth of a degree.
    EXPECT_LE(f.lastTenth, f.firstTenth + 0.05);
    EXPECT_LE(*std::max_element(f.tenths.begin(), f.tenths.end()), f.firstTenth + 0.2);
}

TEST(SyntheticPose, LeavingThePictureIsLostAndResumes) {
    const Figures f = runScenario("leave_reenter");
    ASSERT_EQ(f.error, "");
    EXPECT_GE(f.inits, 2);  // started again once the head is back
    EXPECT_GT(f.tracked, f.inView * 3 / 4);
}

}  // namespace
}  // namespace am::test
