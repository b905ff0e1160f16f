#include "landmark_pose.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "head_pose.h"
#include "param_table.h"

namespace am::vision {
namespace {

using LP = LandmarkPoseParams;
constexpr ParamRange<LP> kLandmarkPoseRanges[] = {
    {"iterations", &LP::iterations, 1, 50},
    {"huberPx", &LP::huberPx, 0.005, 0.5},
    {"maxRmsShare", &LP::maxRmsShare, 0.01, 1},
};

}  // namespace

Status validate(const LandmarkPoseParams& params) {
    return checkRanges<LP>("landmark pose", params, kLandmarkPoseRanges);
}

const std::array<Eigen::Vector3f, 68> kMeanFace68 = {{
    {-75.56f, -41.07f, 9.92f},   {-76.64f, -6.73f, 24.36f},    // 0, 1
    {-75.42f, 10.49f, 24.31f},   {-67.20f, 47.89f, 17.45f},    // 2, 3
    {-59.41f, 62.24f, 6.31f},    {-50.85f, 71.79f, -7.15f},    // 4, 5
    {-32.11f, 85.33f, -28.02f},  {-12.93f, 92.96f, -40.94f},   // 6, 7
    {0.00f, 94.03f, -42.64f},    {12.93f, 92.96f, -40.94f},    // 8, 9
    {32.11f, 85.33f, -28.02f},   {50.85f, 71.79f, -7.15f},     // 10, 11
    {59.41f, 62.24f, 6.31f},     {67.20f, 47.89f, 17.45f},     // 12, 13
    {75.42f, 10.49f, 24.31f},    {76.64f, -6.73f, 24.36f},     // 14, 15
    {75.56f, -41.07f, 9.92f},    {-63.74f, -47.86f, -15.92f},  // 16, 17
    {-49.86f, -48.02f, -37.52f}, {-39.87f, -51.09f, -44.66f},  // 18, 19
    {-27.60f, -51.01f, -50.16f}, {-13.96f, -50.12f, -53.16f},  // 20, 21
    {13.96f, -50.12f, -53.16f},  {27.60f, -51.01f, -50.16f},   // 22, 23
    {39.87f, -51.09f, -44.66f},  {49.86f, -48.02f, -37.52f},   // 24, 25
    {63.74f, -47.86f, -15.92f},  {0.00f, -32.71f, -52.36f},    // 26, 27
    {0.00f, -17.28f, -63.17f},   {0.00f, -3.66f, -72.43f},     // 28, 29
    {0.00f, 4.63f, -75.87f},     {-10.44f, 14.65f, -56.62f},   // 30, 31
    {-5.97f, 20.14f, -58.66f},   {0.00f, 20.89f, -60.58f},     // 32, 33
    {5.97f, 20.14f, -58.66f},    {10.44f, 14.65f, -56.62f},    // 34, 35
    {-44.46f, -26.64f, -31.73f}, {-36.70f, -29.28f, -37.24f},  // 36, 37
    {-27.24f, -29.62f, -38.72f}, {-18.56f, -25.85f, -37.58f},  // 38, 39
    {-27.24f, -23.16f, -37.77f}, {-36.70f, -23.60f, -36.35f},  // 40, 41
    {18.56f, -25.85f, -37.58f},  {27.24f, -29.62f, -38.72f},   // 42, 43
    {36.70f, -29.28f, -37.24f},  {44.46f, -26.64f, -31.73f},   // 44, 45
    {36.70f, -23.60f, -36.35f},  {27.24f, -23.16f, -37.77f},   // 46, 47
    {-24.56f, 43.43f, -42.84f},  {-14.32f, 35.01f, -54.96f},   // 48, 49
    {-7.11f, 33.29f, -58.77f},   {0.00f, 34.06f, -59.80f},     // 50, 51
    {7.11f, 33.29f, -58.77f},    {14.32f, 35.01f, -54.96f},    // 52, 53
    {24.56f, 43.43f, -42.84f},   {13.25f, 51.07f, -52.05f},    // 54, 55
    {7.00f, 52.92f, -54.48f},    {0.00f, 53.65f, -55.35f},     // 56, 57
    {-7.00f, 52.92f, -54.48f},   {-13.25f, 51.07f, -52.05f},   // 58, 59
    {-21.53f, 42.76f, -40.38f},  {-5.33f, 39.93f, -51.38f},    // 60, 61
    {0.00f, 39.94f, -52.19f},    {5.33f, 39.93f, -51.38f},     // 62, 63
    {21.53f, 42.76f, -40.38f},   {5.83f, 45.18f, -53.40f},     // 64, 65
    {0.00f, 45.42f, -54.05f},    {-5.83f, 45.18f, -53.40f},    // 66, 67
}};

namespace {

constexpr int kFirstInnerPoint = 17;  // iBUG 0..16 are the jaw contour
constexpr int kChin = 8;              // the one jaw point that stays put as the head turns
constexpr int kREyeOuter = 36, kLEyeOuter = 45;

// The points the fit uses: the brows, nose, eyes and mouth, and the chin.
constexpr int kUsed = 68 - kFirstInnerPoint + 1;
constexpr std::array<int, kUsed> usedPoints() {
    std::array<int, kUsed> p{};
    p[0] = kChin;
    for (int i = kFirstInnerPoint; i < 68; ++i)
        p[static_cast<size_t>(i - kFirstInnerPoint + 1)] = i;
    return p;
}
constexpr std::array<int, kUsed> kUsedPoints = usedPoints();

// Gauss-Newton from `pose`; returns the RMS reprojection error in pixels.
double refine(const Shape68& shape, double f, double cx, double cy, double huber, int iterations,
              Pose& pose) {
    for (int iter = 0; iter < iterations; ++iter) {
        Mat66 H = Mat66::Zero();
        Vec6 g = Vec6::Zero();
        for (const int i : kUsedPoints) {
            const Vec3 X = pose.toCamera(kMeanFace68[static_cast<size_t>(i)].cast<double>());
            if (X.z() <= 1) return 1e9;
            const Eigen::Vector2d r = HeadPoseTracker::project(X, f, cx, cy) -
                                      shape[static_cast<size_t>(i)].cast<double>();
            const double e = r.norm();
            const double w = e <= huber ? 1.0 : huber / e;
            const Mat26 J = HeadPoseTracker::projectionJacobian(X, f);
            H.noalias() += w * J.transpose() * J;
            g.noalias() += w * J.transpose() * r;
        }
        const Vec6 mu = -H.ldlt().solve(g);
        if (!mu.allFinite()) return 1e9;
        pose = HeadPoseTracker::compose(mu, pose);
        if (mu.head<3>().norm() < 1e-6 && mu.tail<3>().norm() < 1e-4) break;
    }
    // The error at the final pose.
    double sq = 0;
    for (const int i : kUsedPoints) {
        const Vec3 X = pose.toCamera(kMeanFace68[static_cast<size_t>(i)].cast<double>());
        if (X.z() <= 1) return 1e9;
        sq +=
            (HeadPoseTracker::project(X, f, cx, cy) - shape[static_cast<size_t>(i)].cast<double>())
                .squaredNorm();
    }
    return std::sqrt(sq / kUsed);
}

}  // namespace

Status poseFromLandmarks(const Shape68& shape, double focalPx, double cx, double cy,
                         LandmarkPose& out, const LandmarkPoseParams& params, const Pose* start) {
    if (Status st = validate(params); !st) return st;
    for (const Eigen::Vector2f& p : shape)
        if (!p.allFinite()) return fail("landmark pose: a landmark is not a number");
    const double eyes = (shape[kLEyeOuter] - shape[kREyeOuter]).cast<double>().norm();
    if (!(eyes >= 4)) return fail("landmark pose: the eyes are less than 4 px apart");
    if (!fitLandmarkPose(shape, focalPx, cx, cy, out, params, start))
        return fail("landmark pose: the mean face does not fit the landmarks (RMS " +
                    std::to_string(out.rmsPx / eyes) + " of the eye distance)");
    return {};
}

bool fitLandmarkPose(const Shape68& shape, double focalPx, double cx, double cy, LandmarkPose& out,
                     const LandmarkPoseParams& params, const Pose* start) {
    for (const Eigen::Vector2f& p : shape)
        if (!p.allFinite()) return false;
    const double eyes = (shape[kLEyeOuter] - shape[kREyeOuter]).cast<double>().norm();
    if (!(eyes >= 4)) return false;
    const double huber = params.huberPx * eyes;

    Pose best;
    double bestRms = 1e18;
    auto tryFrom = [&](Pose pose) {
        const double rms = refine(shape, focalPx, cx, cy, huber, params.iterations, pose);
        if (rms < bestRms) {
            bestRms = rms;
            best = pose;
        }
    };
    if (start) {
        tryFrom(*start);
    } else {
        // Weak perspective for the depth (the mean face's outer eye corners are 88.9 mm
        // apart), the centroid of the points for the direction.
        const double eyesMm = (kMeanFace68[kLEyeOuter] - kMeanFace68[kREyeOuter]).norm();
        const double z = focalPx * eyesMm / eyes;
        Eigen::Vector2d c = Eigen::Vector2d::Zero();
        Vec3 m = Vec3::Zero();
        for (const int i : kUsedPoints) {
            c += shape[static_cast<size_t>(i)].cast<double>();
            m += kMeanFace68[static_cast<size_t>(i)].cast<double>();
        }
        c /= kUsed;
        m /= kUsed;
        for (const double yaw : {0.0, -30.0, 30.0}) {
            Pose p;
            p.R = Pose::fromEuler({yaw, 0, 0}, Vec3::Zero()).R;
            const Vec3 centre((c.x() - cx) * z / focalPx, (c.y() - cy) * z / focalPx, z);
            p.T = centre - p.R * m;
            tryFrom(p);
        }
    }
    out.rmsPx = bestRms;
    out.eyeDistancePx = eyes;
    if (!(bestRms <= params.maxRmsShare * eyes)) return false;
    out.pose = best;
    out.face = Pose{best.R, best.toCamera(kMeanFaceCentreMm)};
    return true;
}

}  // namespace am::vision
