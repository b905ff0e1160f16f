// The landmark pose (vision/src/landmark_pose.h): the mean face's points projected at known
// poses come back as those poses, noisy points within a bound, and bad shapes fail with a
// reason instead of giving a pose.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "head_pose.h"
#include "landmark_pose.h"

namespace am::vision {
namespace {

constexpr double kF = 600, kCx = 319.5, kCy = 239.5;

Shape68 project(const Pose& pose) {
    Shape68 s;
    for (size_t i = 0; i < s.size(); ++i)
        s[i] = HeadPoseTracker::project(pose.toCamera(kMeanFace68[i].cast<double>()), kF, kCx, kCy)
                   .cast<float>();
    return s;
}

double angleDeg(const Mat3& a, const Mat3& b) {
    return logSO3(a * b.transpose()).norm() * 180 / M_PI;
}

TEST(LandmarkPose, RecoversExactPosesOverTheRangeItStartsFrom) {
    for (const double yaw : {-45.0, -30.0, -10.0, 0.0, 20.0, 40.0})
        for (const double pitch : {-20.0, 0.0, 15.0})
            for (const double roll : {-15.0, 0.0, 10.0}) {
                const Pose truth = Pose::fromEuler({yaw, pitch, roll}, Vec3(30, -20, 600));
                LandmarkPose lp;
                ASSERT_TRUE(poseFromLandmarks(project(truth), kF, kCx, kCy, lp))
                    << yaw << " " << pitch;
                EXPECT_LT(angleDeg(lp.pose.R, truth.R), 0.05) << yaw << " " << pitch << " " << roll;
                EXPECT_LT((lp.pose.T - truth.T).norm(), 0.5);
                EXPECT_LT(lp.rmsPx, 0.01);
                // `face` is the same rotation at the cylinder's axis point.
                EXPECT_LT((lp.face.T - truth.toCamera(kMeanFaceCentreMm)).norm(), 0.5);
            }
}

// Points off by 1.5 px in x and y (about what the cascade's NME of 0.03-0.05 gives on a face
// with the eyes 90 px apart, at 600 mm): measured 1.09 deg mean rotation error over 200
// draws, 3.26 at worst.
TEST(LandmarkPose, NoisyPointsGiveANearbyPose) {
    std::mt19937 rng(7);
    std::normal_distribution<float> noise(0.f, 1.5f);
    double worst = 0, sum = 0;
    const int draws = 200;
    for (int k = 0; k < draws; ++k) {
        const Pose truth = Pose::fromEuler({-30.0 + 60.0 * k / draws, 5, -5}, Vec3(0, 0, 600));
        Shape68 s = project(truth);
        for (auto& p : s) p += Eigen::Vector2f(noise(rng), noise(rng));
        LandmarkPose lp;
        ASSERT_TRUE(poseFromLandmarks(s, kF, kCx, kCy, lp));
        const double e = angleDeg(lp.pose.R, truth.R);
        worst = std::max(worst, e);
        sum += e;
    }
    std::printf("1.5 px noise: rotation error mean %.2f, worst %.2f deg\n", sum / draws, worst);
    EXPECT_LT(sum / draws, 1.5);
    EXPECT_LT(worst, 4.0);
}

TEST(LandmarkPose, StartsFromAGivenPose) {
    const Pose truth = Pose::fromEuler({25, -8, 4}, Vec3(-40, 10, 700));
    const Pose near = Pose::fromEuler({20, -5, 0}, Vec3(-35, 5, 650));
    LandmarkPose lp;
    LandmarkPoseParams params;
    ASSERT_TRUE(poseFromLandmarks(project(truth), kF, kCx, kCy, lp, params, &near));
    EXPECT_LT(angleDeg(lp.pose.R, truth.R), 0.05);
}

TEST(LandmarkPose, ShapesThatAreNoFaceFailWithAReason) {
    LandmarkPose lp;
    Shape68 point{};
    for (auto& p : point) p = Eigen::Vector2f(100, 100);
    Status st = poseFromLandmarks(point, kF, kCx, kCy, lp);
    ASSERT_FALSE(st);
    EXPECT_NE(st.error().find("eyes"), std::string::npos) << st.error();

    Shape68 nan = project(Pose::fromEuler({0, 0, 0}, Vec3(0, 0, 600)));
    nan[30].x() = std::nanf("");
    st = poseFromLandmarks(nan, kF, kCx, kCy, lp);
    ASSERT_FALSE(st);
    EXPECT_NE(st.error().find("not a number"), std::string::npos) << st.error();

    // The mean face mirrored top to bottom is no face the mean face can be posed into.
    Shape68 flipped = project(Pose::fromEuler({0, 0, 0}, Vec3(0, 0, 600)));
    for (auto& p : flipped) p.y() = static_cast<float>(2 * kCy) - p.y();
    std::swap(flipped[36], flipped[45]);
    st = poseFromLandmarks(flipped, kF, kCx, kCy, lp);
    ASSERT_FALSE(st) << "posed at yaw " << lp.pose.euler().yaw;
    EXPECT_NE(st.error().find("does not fit"), std::string::npos) << st.error();
}

// The head model started at a landmark pose takes that rotation, and its face in millimetres
// (T over faceScale) is where the pose put it.
TEST(LandmarkPose, StartsTheHeadModelAtThePose) {
    GrayImage img(640, 480);
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            img.row(y)[x] =
                static_cast<uint8_t>(128 + 60 * std::sin(x * 0.21) * std::cos(y * 0.17));
    PyramidParams pp;
    pp.gradients = true;
    pp.maxLevel = 2;
    Pyramid pyr;
    ASSERT_TRUE(pyr.build(img.view(), pp));
    HeadPoseParams hp;
    hp.focalPx = kF;
    HeadPoseTracker head(hp);
    const Pose face = Pose::fromEuler({25, 5, -3}, Vec3(10, 0, 600));
    ASSERT_TRUE(head.init(pyr, face, kMeanFaceSizeMm));
    EXPECT_LT(angleDeg(head.pose().R, face.R), 1e-6);
    EXPECT_LT((head.pose().T / head.faceScale() - face.T).norm(), 1e-6);
    EXPECT_FALSE(head.init(pyr, Pose::fromEuler({0, 0, 0}, Vec3(0, 0, -600)), kMeanFaceSizeMm));
}

}  // namespace
}  // namespace am::vision
