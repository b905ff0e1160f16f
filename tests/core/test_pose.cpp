// Pose conventions of METHOD.md section 0, and the rotation helpers.
#include <gtest/gtest.h>

#include <random>

#include "core/pose.h"

namespace am {
namespace {

TEST(Pose, EulerAnglesFollowTheMethodConventions) {
    // yaw > 0 turns the face normal (0, 0, -1) toward image left (-x).
    const Vec3 normal(0, 0, -1);
    const Pose yaw = Pose::fromEuler({20, 0, 0}, Vec3::Zero());
    EXPECT_LT((yaw.R * normal).x(), -0.3);
    // pitch > 0 tilts it down (+y in the image).
    const Pose pitch = Pose::fromEuler({0, 20, 0}, Vec3::Zero());
    EXPECT_GT((pitch.R * normal).y(), 0.3);
    // roll > 0 turns the head clockwise as the image shows it: the head's up (0, -1, 0)
    // moves toward image right (+x).
    const Pose roll = Pose::fromEuler({0, 0, 20}, Vec3::Zero());
    EXPECT_GT((roll.R * Vec3(0, -1, 0)).x(), 0.3);
}

TEST(Pose, EulerRoundTripsOverTheTrackedRange) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> yaw(-80, 80), other(-40, 40);
    for (int i = 0; i < 1000; ++i) {
        const EulerDeg a{yaw(rng), other(rng), other(rng)};
        const EulerDeg b = Pose::fromEuler(a, Vec3::Zero()).euler();
        EXPECT_NEAR(a.yaw, b.yaw, 1e-9);
        EXPECT_NEAR(a.pitch, b.pitch, 1e-9);
        EXPECT_NEAR(a.roll, b.roll, 1e-9);
    }
}

TEST(Pose, ComposeAndInverse) {
    const Pose a = Pose::fromEuler({10, -5, 3}, Vec3(10, -20, 600));
    const Pose b = Pose::fromEuler({-30, 12, 0}, Vec3(-5, 4, 20));
    const Vec3 p(30, -40, 50);
    EXPECT_LT(((a * b).toCamera(p) - a.toCamera(b.toCamera(p))).norm(), 1e-9);
    EXPECT_LT((a.inverse().toCamera(a.toCamera(p)) - p).norm(), 1e-9);
    EXPECT_LT((a.toHead(a.toCamera(p)) - p).norm(), 1e-9);
}

TEST(Pose, ExpLogAndOrthonormalize) {
    const Vec3 w(0.3, -0.2, 0.1);
    const Mat3 R = expSO3(w);
    EXPECT_LT((R * R.transpose() - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT((logSO3(R) - w).norm(), 1e-12);
    // Small angles: exp(w) is I + [w]x to first order.
    const Vec3 s(1e-7, -2e-7, 3e-7);
    EXPECT_LT((logSO3(expSO3(s)) - s).norm(), 1e-15);
    Mat3 noisy = R;
    noisy(0, 1) += 1e-3;
    noisy(2, 0) -= 2e-3;
    const Mat3 fixed = orthonormalize(noisy);
    EXPECT_LT((fixed * fixed.transpose() - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(fixed.determinant(), 1.0, 1e-12);
    EXPECT_LT((fixed - R).norm(), 3e-3);
}

}  // namespace
}  // namespace am
