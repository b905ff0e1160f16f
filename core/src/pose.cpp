#include "core/pose.h"

#include <Eigen/SVD>
#include <cmath>

namespace am {
namespace {
constexpr double kDeg = M_PI / 180.0;
}

Pose Pose::fromEuler(const EulerDeg& a, const Vec3& T) {
    const Mat3 R = (Eigen::AngleAxisd(a.yaw * kDeg, Vec3::UnitY()) *
                    Eigen::AngleAxisd(a.pitch * kDeg, Vec3::UnitX()) *
                    Eigen::AngleAxisd(a.roll * kDeg, Vec3::UnitZ()))
                       .toRotationMatrix();
    return {R, T};
}

EulerDeg Pose::euler() const {
    // R = Ry(yaw) Rx(pitch) Rz(roll):
    //   R(1,2) = -sin(pitch); R(0,2) = sin(yaw)cos(pitch); R(2,2) = cos(yaw)cos(pitch);
    //   R(1,0) = cos(pitch)sin(roll); R(1,1) = cos(pitch)cos(roll).
    const double pitch = std::asin(std::clamp(-R(1, 2), -1.0, 1.0));
    const double yaw = std::atan2(R(0, 2), R(2, 2));
    const double roll = std::atan2(R(1, 0), R(1, 1));
    return {yaw / kDeg, pitch / kDeg, roll / kDeg};
}

Mat3 expSO3(const Vec3& w) {
    const double theta = w.norm();
    if (theta < 1e-12) {
        Mat3 W;
        W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
        return Mat3::Identity() + W;
    }
    return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

Vec3 logSO3(const Mat3& R) {
    const Eigen::AngleAxisd aa(R);
    return aa.axis() * aa.angle();
}

Mat3 orthonormalize(const Mat3& M) {
    const Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 R = svd.matrixU() * svd.matrixV().transpose();
    if (R.determinant() < 0) {
        Mat3 U = svd.matrixU();
        U.col(2) *= -1;
        R = U * svd.matrixV().transpose();
    }
    return R;
}

}  // namespace am
