// The feature-point tracker's own behaviour (vision/src/feature_tracker.h) on the CPU-rendered
// cylinder scene: the back-projection's arithmetic against a known image shift, the
// re-finding of a point that cannot be tracked, bad starts, the One Euro filter, and no
// allocation per frame. Accuracy on a face (expressions, leak under head rotation, jitter)
// is measured on the synthetic head: tests/integration/test_synthetic_features.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "alloc_counter.h"
#include "cylinder_scene.h"
#include "feature_tracker.h"
#include "head_pose.h"
#include "jacobian.h"

namespace am::vision {
namespace {

constexpr int kW = test::CylinderPair::kW, kH = test::CylinderPair::kH;
constexpr double kF = test::CylinderPair::kF;
constexpr size_t kN = static_cast<size_t>(kFeatureCount);

struct Scene {
    GrayImage image;
    Pyramid pyramid;
    Box box;
    std::array<Eigen::Vector2f, kN> points;

    explicit Scene(const GrayImage& img) : image(img) {
        PyramidParams p;
        p.gradients = true;
        p.maxLevel = 2;
        (void)pyramid.build(image.view(), p);
        box = test::CylinderPair::box();
        points = test::CylinderPair::featurePoints();
    }
    void rebuild() {
        PyramidParams p;
        p.gradients = true;
        p.maxLevel = 2;
        (void)pyramid.build(image.view(), p);
    }
};

GrayImage frontal() {
    return test::renderCylinder({Pose::fromEuler({0, 0, 0}, Vec3(0, 0, 600))}, kW, kH, kF, 80);
}

// The image moved right by `dx` whole pixels (the left edge repeated).
GrayImage shifted(const GrayImage& src, int dx) {
    GrayImage out(src.width(), src.height());
    for (int y = 0; y < src.height(); ++y)
        for (int x = 0; x < src.width(); ++x) out(x, y) = src(std::max(0, x - dx), y);
    return out;
}

HeadPoseParams headParams() {
    HeadPoseParams p;
    p.focalPx = kF;
    return p;
}

TEST(FeatureTracker, StillFrameGivesNoDisplacement) {
    Scene a(frontal());
    HeadPoseTracker head(headParams());
    ASSERT_TRUE(head.init(a.pyramid, a.box));
    FeatureTracker features;
    ASSERT_TRUE(features.init(a.pyramid, head, a.points));
    std::array<FeaturePoint, kN> out{};
    for (int n = 0; n < 5; ++n) features.track(a.pyramid, a.pyramid, head, 1.0 / 30, out);
    for (size_t i = 0; i < kN; ++i) {
        EXPECT_LT(out[i].dv.norm(), 0.02) << kFeatureNames[i];
        EXPECT_NEAR(out[i].x, a.points[i].x(), 0.02) << kFeatureNames[i];
        EXPECT_GT(out[i].confidence, 0.9f) << kFeatureNames[i];
        EXPECT_NE(features.status()[i], FeatureStatus::Refound) << kFeatureNames[i];
    }
}

// The head pose kept, the picture moved 2 px right: each point's ray turns by 2 px, and on
// its plane (facing the camera at this frontal pose) that is 2 * z / f across, z its depth.
// Output units: mm of a face with 90 mm between the outer eye corners.
TEST(FeatureTracker, ImageShiftBecomesDisplacementOnEachPointsPlane) {
    Scene a(frontal());
    Scene b(shifted(a.image, 2));
    HeadPoseTracker head(headParams());
    ASSERT_TRUE(head.init(a.pyramid, a.box));
    FeatureTrackerParams params;
    params.smooth = false;
    params.anchorNearDeg = 0;
    params.stabilise = false;  // it would take the common shift for a pose error (below)
    FeatureTracker features(params);
    ASSERT_TRUE(features.init(a.pyramid, head, a.points));
    std::array<FeaturePoint, kN> out{};
    features.track(a.pyramid, b.pyramid, head, 1.0 / 30, out);
    const double toOutput = kOuterEyeMm / features.eyeDistanceMm();
    for (size_t i = 0; i < kN; ++i) {
        const double z = head.pose().toCamera(features.neutral()[i]).z();
        const double expected = 2.0 * z / kF * toOutput;
        EXPECT_NEAR(out[i].dv.x(), expected, 0.03 * expected) << kFeatureNames[i];
        EXPECT_NEAR(out[i].dv.y(), 0.0, 0.03 * expected) << kFeatureNames[i];
        EXPECT_EQ(out[i].dv.z(), 0.0) << kFeatureNames[i];
        EXPECT_NEAR(out[i].x, a.points[i].x() + 2, 0.05) << kFeatureNames[i];
    }
}

// The same shift with the stabilisation on: every point moved alike, the eye corners and
// the nose with them, which is the head pose being wrong by a small motion, not an
// expression: it is taken out of every point (the 2 px were worth 2.5 mm).
TEST(FeatureTracker, StabilisationTakesOutWhatThePoseMissed) {
    Scene a(frontal());
    Scene b(shifted(a.image, 2));
    HeadPoseTracker head(headParams());
    ASSERT_TRUE(head.init(a.pyramid, a.box));
    FeatureTrackerParams params;
    params.smooth = false;
    params.anchorNearDeg = 0;
    FeatureTracker features(params);
    ASSERT_TRUE(features.init(a.pyramid, head, a.points));
    std::array<FeaturePoint, kN> out{};
    features.track(a.pyramid, b.pyramid, head, 1.0 / 30, out);
    for (size_t i = 0; i < kN; ++i) EXPECT_LT(out[i].dv.norm(), 0.1) << kFeatureNames[i];
    // What it took out at each stable point: the shift, 2 px at that point's depth (a shift
    // of the whole picture is a small turn about the camera: a rotation and a translation
    // in the head frame).
    for (const Feature f : {Feature::REyeOuter, Feature::LEyeInner, Feature::NoseTip}) {
        const Vec3& v = features.neutral()[static_cast<size_t>(f)];
        const double z = head.pose().toCamera(v).z();
        const Vec3 removed = features.correctionT() + features.correctionW().cross(v);
        EXPECT_NEAR(removed.x(), 2.0 * z / kF, 0.05 * 2.0 * z / kF)
            << kFeatureNames[static_cast<size_t>(f)];
        EXPECT_NEAR(removed.y(), 0.0, 0.05 * 2.0 * z / kF) << kFeatureNames[static_cast<size_t>(f)];
    }
}

// The light falls to 60 % with nothing moving. LK compares grey levels: unmatched, the
// windows no longer fit (residual beyond the limit) and the points are lost, re-found from
// the head model alone; matched to the first frame's brightness they are tracked and stay
// put (the 0.2 mm is the rounding of the darker image's grey levels).
TEST(FeatureTracker, LightChangeIsNotMotion) {
    Scene a(frontal());
    GrayImage darker = a.image;
    for (int y = 0; y < darker.height(); ++y)
        for (int x = 0; x < darker.width(); ++x)
            darker(x, y) = static_cast<uint8_t>(std::lround(a.image(x, y) * 0.6));
    Scene b(darker);
    struct Outcome {
        double gain = 0, worstDv = 0;
        int refound = 0;
    };
    auto run = [&](bool match) {
        Outcome o;
        HeadPoseTracker head(headParams());
        EXPECT_TRUE(head.init(a.pyramid, a.box));
        FeatureTrackerParams params;
        params.smooth = false;
        params.matchBrightness = match;
        FeatureTracker features(params);
        EXPECT_TRUE(features.init(a.pyramid, head, a.points));
        std::array<FeaturePoint, kN> out{};
        features.track(a.pyramid, b.pyramid, head, 1.0 / 30, out);
        o.gain = features.gain();
        for (const FeaturePoint& p : out) o.worstDv = std::max(o.worstDv, p.dv.norm());
        for (const FeatureStatus st : features.status()) o.refound += st == FeatureStatus::Refound;
        return o;
    };
    const Outcome matched = run(true), raw = run(false);
    std::printf(
        "light to 60 %%: gain %.3f; matched: %d of 17 re-found, worst |dv| %.3f mm; unmatched: %d "
        "re-found\n",
        matched.gain, matched.refound, matched.worstDv, raw.refound);
    EXPECT_NEAR(matched.gain, 0.6, 0.01);
    EXPECT_EQ(matched.refound, 0);
    EXPECT_LT(matched.worstDv, 0.3);
    EXPECT_GE(raw.refound, 12);
}

// A flat patch over the nose tip in the next frame: LK finds no texture there, the point
// is re-found from the head model (the nose has no neighbours: its last dv, here 0) with a
// low confidence, and the others are unaffected. (The stabilisation then works from the
// four eye corners alone.)
TEST(FeatureTracker, UntrackablePointIsRefoundWithLowConfidence) {
    Scene a(frontal());
    Scene b(frontal());
    const Eigen::Vector2f nose = a.points[static_cast<size_t>(Feature::NoseTip)];
    for (int y = -9; y <= 9; ++y)
        for (int x = -9; x <= 9; ++x)
            b.image(static_cast<int>(nose.x()) + x, static_cast<int>(nose.y()) + y) = 128;
    b.rebuild();
    HeadPoseTracker head(headParams());
    ASSERT_TRUE(head.init(a.pyramid, a.box));
    FeatureTracker features;
    ASSERT_TRUE(features.init(a.pyramid, head, a.points));
    std::array<FeaturePoint, kN> out{};
    features.track(a.pyramid, b.pyramid, head, 1.0 / 30, out);
    const size_t k = static_cast<size_t>(Feature::NoseTip);
    EXPECT_EQ(features.status()[k], FeatureStatus::Refound);
    EXPECT_FLOAT_EQ(out[k].confidence, 0.25f);
    EXPECT_LT(out[k].dv.norm(), 0.05);  // its last dv, 0, less the stabilisation's few um
    EXPECT_NEAR(out[k].x, nose.x(), 0.03);
    int refound = 0;
    for (const FeatureStatus s : features.status()) refound += s == FeatureStatus::Refound;
    EXPECT_EQ(refound, 1);
    for (size_t i = 0; i < kN; ++i) {
        if (i == k) continue;
        EXPECT_NE(features.status()[i], FeatureStatus::Refound) << kFeatureNames[i];
    }
}

TEST(FeatureTracker, RefusesBadStarts) {
    Scene a(frontal());
    HeadPoseTracker head(headParams());
    FeatureTracker features;
    auto s = features.init(a.pyramid, head, a.points);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error(), "features: no head pose to start from");
    ASSERT_TRUE(head.init(a.pyramid, a.box));
    auto outside = a.points;
    outside[0].x() = -3;
    s = features.init(a.pyramid, head, outside);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error(), "features: a feature point lies outside the picture");
    auto together = a.points;
    together[static_cast<size_t>(Feature::LEyeOuter)] =
        together[static_cast<size_t>(Feature::REyeOuter)];
    s = features.init(a.pyramid, head, together);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error(), "features: the eye corners are too close together");
    // Not initialised: track() gives points with confidence 0.
    std::array<FeaturePoint, kN> out{};
    out[3].confidence = 1;
    features.track(a.pyramid, a.pyramid, head, 1.0 / 30, out);
    for (const FeaturePoint& p : out) EXPECT_EQ(p.confidence, 0.f);
}

TEST(FeatureTracker, TrackingAllocatesNothing) {
    Scene a(frontal());
    Scene b(test::renderCylinder({Pose::fromEuler({3, -2, 1}, Vec3(3, -2, 605))}, kW, kH, kF, 80));
    HeadPoseTracker head(headParams());
    ASSERT_TRUE(head.init(a.pyramid, a.box));
    FeatureTracker features;
    ASSERT_TRUE(features.init(a.pyramid, head, a.points));
    std::array<FeaturePoint, kN> out{};
    ASSERT_TRUE(head.track(b.pyramid).tracked);
    features.track(a.pyramid, b.pyramid, head, 1.0 / 30, out);  // warm-up
    const long before = test::allocations();
    for (int n = 0; n < 6; ++n) {
        const bool toA = n % 2 == 0;
        ASSERT_TRUE(head.track(toA ? a.pyramid : b.pyramid).tracked);
        features.track(toA ? b.pyramid : a.pyramid, toA ? a.pyramid : b.pyramid, head, 1.0 / 30,
                       out);
    }
    EXPECT_EQ(test::allocations() - before, 0);
}

// The One Euro filter: white noise of 0.1 mm on a still point (what LK's sub-pixel noise
// amounts to) is cut to under half (the 1 Hz cutoff at 30 Hz alone would keep 0.31 of it;
// the noise's own speed opens the cutoff a little), and a step is followed within a few frames once
// the speed term opens the cutoff; without it (beta 0) the same step takes several times longer.
TEST(OneEuroFilter, RemovesJitterAndFollowsSteps) {
    const OneEuroParams p{1.0, 0.3, 1.0};
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0, 0.1);
    OneEuroFilter3 f;
    double sum = 0;
    const int n = 600;
    for (int i = 0; i < n; ++i) {
        const Vec3 y = f.filter(Vec3(noise(rng), 0, 0), 1.0 / 30, p);
        if (i >= 30) sum += y.x() * y.x();
    }
    const double rms = std::sqrt(sum / (n - 30));
    std::printf("One Euro: noise 0.1 -> %.4f RMS\n", rms);
    EXPECT_LT(rms, 0.05);
    EXPECT_GT(rms, 0.01);  // it filters, it does not freeze

    auto framesTo90 = [](const OneEuroParams& params) {
        OneEuroFilter3 g;
        (void)g.filter(Vec3::Zero(), 1.0 / 30, params);
        for (int i = 1; i < 300; ++i)
            if (g.filter(Vec3(10, 0, 0), 1.0 / 30, params).x() >= 9) return i;
        return 300;
    };
    const int fast = framesTo90(p);
    const int slow = framesTo90({1.0, 0.0, 1.0});
    EXPECT_LE(fast, 4);
    EXPECT_GE(slow, 3 * fast);
    // The first sample passes unchanged; a zero time step is taken as a restart.
    OneEuroFilter3 h;
    EXPECT_EQ(h.filter(Vec3(1, 2, 3), 1.0 / 30, p), Vec3(1, 2, 3));
    EXPECT_EQ(h.filter(Vec3(4, 5, 6), 0.0, p), Vec3(4, 5, 6));
}

// The stabilisation's least-squares rows are the Jacobian of the image-plane motion of a
// stable point under the small rigid motion (t_x, t_y, w_x, w_y, w_z): x and y of t + w x v0.
TEST(FeatureTracker, StabilisationRowsMatchCentralDifferences) {
    for (const Vec3& v0 : {Vec3(-45, -38, -47), Vec3(0, -7, -91), Vec3(19, -37, -53)}) {
        test::expectJacobianNear(
            "stabilisation", FeatureTracker::stabilisationRows(v0),
            [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
                const Vec3 t(x(0), x(1), 0), w(x(2), x(3), x(4));
                return (t + w.cross(v0)).head<2>();
            },
            Eigen::VectorXd::Zero(5));
    }
}

}  // namespace
}  // namespace am::vision
