// The cylindrical head model tracker against exact truth: a textured cylinder rendered on
// the CPU (ray cast per pixel, 2x2 supersampled) at scripted poses in front of a textured
// background. This checks the registration itself; the face-mesh scenarios of the
// synthetic camera build on it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "alloc_counter.h"
#include "cylinder_scene.h"
#include "head_pose.h"
#include "jacobian.h"

namespace am::vision {
namespace {

constexpr double kDeg = M_PI / 180.0;
// The BU clip's size and a webcam's field of view; the face about 90 px wide.
constexpr int kW = 320, kH = 240;
constexpr double kF = 300, kR = 80;
using test::Scene;
GrayImage render(const Scene& s) {
    return test::renderCylinder(s, kW, kH, kF, kR);
}

Pyramid pyramidOf(const GrayImage& image) {
    Pyramid p;
    PyramidParams params;
    params.gradients = true;
    EXPECT_TRUE(p.build(image.view(), params).ok());
    return p;
}

// The face box the detector would give for a frontal cylinder at `T`.
Box boxFor(const Vec3& T) {
    const double cx = (kW - 1) * 0.5, cy = (kH - 1) * 0.5;
    const double w = kF * 0.875 * 2 * kR / T.z();
    const double h = w * 1.1;
    const double u = kF * T.x() / T.z() + cx, v = kF * T.y() / T.z() + cy;
    return {static_cast<int>(u - w / 2), static_cast<int>(v - h / 2), static_cast<int>(w),
            static_cast<int>(h)};
}

Pose poseAt(double yaw, double pitch, double roll, const Vec3& T) {
    return Pose::fromEuler({yaw, pitch, roll}, T);
}

HeadPoseParams params() {
    HeadPoseParams p;
    p.focalPx = kF;
    // The scene is an exact circular cylinder whose box (boxFor) spans 0.875 of its width.
    p.depthRatio = 1;
    p.faceWidthShare = 0.875;
    return p;
}

TEST(HeadPose, JacobianMatchesCentralDifferences) {
    const Vec3 X(23, -41, 612);
    test::expectJacobianNear(
        "projection", HeadPoseTracker::projectionJacobian(X, kF),
        [&](const Eigen::VectorXd& mu) -> Eigen::VectorXd {
            return HeadPoseTracker::project(HeadPoseTracker::applyTwist(mu, X), kF, 0, 0);
        },
        Vec6::Zero());
}

// The row the registration loop builds per template point: the derivative of the image
// intensity at the moved point's projection. On an image whose intensity is linear,
// I(u, v) = gx u + gy v, that derivative is exact, so the row must match the differences of
// I(project(applyTwist(mu, X))) at several points and gradients.
TEST(HeadPose, IntensityJacobianMatchesCentralDifferences) {
    const std::array<Vec3, 3> points = {Vec3(23, -41, 612), Vec3(-60, 15, 480), Vec3(5, 70, 900)};
    const std::array<Eigen::Vector2d, 3> gradients = {
        Eigen::Vector2d(3.5, -1.25), Eigen::Vector2d(-2, 0.5), Eigen::Vector2d(0.1, 4)};
    for (size_t i = 0; i < points.size(); ++i) {
        const Vec3& X = points[i];
        const Eigen::Vector2d& g = gradients[i];
        test::expectJacobianNear(
            "intensity at point " + std::to_string(i),
            HeadPoseTracker::intensityJacobian(X, g.x(), g.y(), kF).transpose(),
            [&](const Eigen::VectorXd& mu) -> Eigen::VectorXd {
                const Eigen::Vector2d uv =
                    HeadPoseTracker::project(HeadPoseTracker::applyTwist(mu, X), kF, 0, 0);
                return Eigen::VectorXd::Constant(1, g.dot(uv));
            },
            Vec6::Zero());
    }
}

TEST(HeadPose, ComposeKeepsRotationsOrthonormal) {
    Pose p = poseAt(10, -5, 3, Vec3(0, 0, 600));
    Vec6 mu;
    mu << 0.01, -0.02, 0.005, 1, -2, 3;
    for (int i = 0; i < 1000; ++i) p = HeadPoseTracker::compose(mu, p);
    EXPECT_LT((p.R * p.R.transpose() - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(p.R.determinant(), 1.0, 1e-12);
}

// One registration on a known small motion recovers it.
TEST(HeadPose, OneFrameRecoversAKnownMotion) {
    const Vec3 T0(5, -8, 480);
    const Scene a{poseAt(0, 0, 0, T0)};
    const Scene b{poseAt(3.0, -2.0, 1.5, T0 + Vec3(3, -2, 8))};
    const Pyramid pa = pyramidOf(render(a)), pb = pyramidOf(render(b));
    HeadPoseTracker tracker(params());
    ASSERT_TRUE(tracker.init(pa, boxFor(T0)).ok());
    const PoseUpdate u = tracker.track(pb);
    ASSERT_TRUE(u.tracked) << toString(u.reason);
    // Relative motion from frame a to b, as the tracker sees it (its own T0 estimate aside).
    const Mat3 dTrue = b.pose.R * a.pose.R.transpose();
    const Mat3 dEst = tracker.pose().R;  // started at R = I
    const double errDeg =
        std::acos(std::clamp(((dTrue.transpose() * dEst).trace() - 1) / 2, -1.0, 1.0)) / kDeg;
    EXPECT_LT(errDeg, 0.3);
    const EulerDeg e = tracker.pose().euler();
    EXPECT_NEAR(e.yaw, 3.0, 0.3);
    EXPECT_NEAR(e.pitch, -2.0, 0.3);
    EXPECT_NEAR(e.roll, 1.5, 0.3);
    EXPECT_GT(u.inlierShare, 0.9);
}

TEST(HeadPose, TrackingAllocatesNothing) {
    const Vec3 T0(0, 0, 480);
    const Pyramid pa = pyramidOf(render({poseAt(0, 0, 0, T0)}));
    const Pyramid pb = pyramidOf(render({poseAt(4, 2, 0, T0)}));
    HeadPoseTracker tracker(params());
    ASSERT_TRUE(tracker.init(pa, boxFor(T0)).ok());
    ASSERT_TRUE(tracker.track(pb).tracked);
    const long before = test::allocations();
    for (int i = 0; i < 4; ++i) ASSERT_TRUE(tracker.track(i % 2 ? pb : pa).tracked);
    EXPECT_EQ(test::allocations() - before, 0);
}

struct SequenceError {
    double yaw = 0, pitch = 0, roll = 0;
    double firstTenth = 0, lastTenth = 0;  // mean of the three angles' errors
    int lost = 0;
};

// Tracks `frames` frames of a scripted motion and pools the absolute angle errors, first
// frame zeroed in both (as the head-pose literature evaluates).
SequenceError runSequence(int frames, const std::function<Scene(int)>& script) {
    SequenceError out;
    HeadPoseTracker tracker(params());
    const Scene first = script(0);
    EXPECT_TRUE(tracker.init(pyramidOf(render(first)), boxFor(first.pose.T)).ok());
    const EulerDeg truth0 = first.pose.euler();
    const int tenth = std::max(1, frames / 10);
    for (int i = 1; i < frames; ++i) {
        const Scene s = script(i);
        const PoseUpdate u = tracker.track(pyramidOf(render(s)));
        if (!u.tracked) {
            std::printf("lost at frame %d: %s\n", i, toString(u.reason));
            ++out.lost;
            break;
        }
        const EulerDeg t = s.pose.euler(), e = tracker.pose().euler();
        const double ey = std::abs((e.yaw) - (t.yaw - truth0.yaw));
        const double ep = std::abs((e.pitch) - (t.pitch - truth0.pitch));
        const double er = std::abs((e.roll) - (t.roll - truth0.roll));
        out.yaw += ey;
        out.pitch += ep;
        out.roll += er;
        if (i <= tenth) out.firstTenth += (ey + ep + er) / 3;
        if (i >= frames - tenth) out.lastTenth += (ey + ep + er) / 3;
    }
    const double n = frames - 1;
    out.yaw /= n;
    out.pitch /= n;
    out.roll /= n;
    out.firstTenth /= tenth;
    out.lastTenth /= tenth;
    return out;
}

TEST(HeadPose, FollowsTurnsOfFortyFiveDegreesAndNods) {
    const int frames = 90;
    const Vec3 T0(0, 0, 480);
    const SequenceError e = runSequence(frames, [&](int i) {
        const double t = static_cast<double>(i) / (frames - 1);
        return Scene{poseAt(45 * std::sin(2 * M_PI * t), 20 * std::sin(4 * M_PI * t),
                            10 * std::sin(2 * M_PI * t),
                            T0 + Vec3(20 * std::sin(2 * M_PI * t), 0, 0))};
    });
    std::printf(
        "yaw +-45, pitch +-20, roll +-10: MAE yaw %.2f pitch %.2f roll %.2f deg; first/last "
        "tenth %.2f/%.2f deg\n",
        e.yaw, e.pitch, e.roll, e.firstTenth, e.lastTenth);
    EXPECT_EQ(e.lost, 0);
    EXPECT_LT(e.yaw, 1.5);
    EXPECT_LT(e.pitch, 1.5);
    EXPECT_LT(e.roll, 1.5);
}

// No drift: the visitor looks at the mirror for the first and the last tenth and turns and
// nods in between; back at the start, the error is no larger than it was at the start
// (plus a tenth of a degree).
TEST(HeadPose, DoesNotDrift) {
    const int frames = 120, still = frames / 10;
    const Vec3 T0(0, 0, 480);
    const SequenceError e = runSequence(frames, [&](int i) {
        const double t =
            std::clamp(static_cast<double>(i - still) / (frames - 2 * still), 0.0, 1.0);
        return Scene{poseAt(40 * std::sin(4 * M_PI * t), 15 * std::sin(6 * M_PI * t),
                            8 * std::sin(2 * M_PI * t), T0)};
    });
    std::printf(
        "drift: first tenth %.3f deg, last tenth %.3f deg (MAE yaw %.2f pitch %.2f roll "
        "%.2f)\n",
        e.firstTenth, e.lastTenth, e.yaw, e.pitch, e.roll);
    EXPECT_EQ(e.lost, 0);
    EXPECT_LE(e.lastTenth, e.firstTenth + 0.1);
}

TEST(HeadPose, SurvivesALightingChange) {
    const int frames = 60;
    const Vec3 T0(0, 0, 480);
    const SequenceError e = runSequence(frames, [&](int i) {
        const double t = static_cast<double>(i) / (frames - 1);
        Scene s{poseAt(30 * std::sin(2 * M_PI * t), 10 * std::sin(2 * M_PI * t), 0, T0)};
        s.light = 1.0 - 0.35 * t;  // the room darkens by a third
        return s;
    });
    std::printf("lighting -35%%: MAE yaw %.2f pitch %.2f roll %.2f deg\n", e.yaw, e.pitch, e.roll);
    EXPECT_EQ(e.lost, 0);
    EXPECT_LT(e.yaw, 2.5);
    EXPECT_LT(e.pitch, 2.5);
    EXPECT_LT(e.roll, 2.5);
}

TEST(HeadPose, ReportsLostWhenTheFaceIsCoveredOrGone) {
    const Vec3 T0(0, 0, 480);
    const Scene a{poseAt(0, 0, 0, T0)};
    HeadPoseTracker tracker(params());
    ASSERT_TRUE(tracker.init(pyramidOf(render(a)), boxFor(T0)).ok());
    // Covered: the face replaced by noise.
    GrayImage covered = render(a);
    std::mt19937 rng(5);
    const Box box = boxFor(T0);
    for (int y = box.y; y < box.y + box.h; ++y)
        for (int x = box.x; x < box.x + box.w; ++x)
            covered(x, y) = static_cast<uint8_t>(rng() & 0xff);
    const PoseUpdate u = tracker.track(pyramidOf(covered));
    EXPECT_FALSE(u.tracked);
    EXPECT_NE(u.reason, LostReason::None);
    EXPECT_FALSE(tracker.initialised());

    // Gone: the head has left the picture.
    ASSERT_TRUE(tracker.init(pyramidOf(render(a)), boxFor(T0)).ok());
    const Scene gone{poseAt(0, 0, 0, T0 + Vec3(2000, 0, 0))};
    const PoseUpdate v = tracker.track(pyramidOf(render(gone)));
    EXPECT_FALSE(v.tracked);
}

}  // namespace
}  // namespace am::vision
