// Head pose: rotation R and translation T (mm) of the head frame in camera coordinates,
// with the conventions of METHOD.md section 0 (x right, y down, z forward;
// R = Ry(yaw) * Rx(pitch) * Rz(roll)).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace am {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

struct EulerDeg {
    double yaw = 0;
    double pitch = 0;
    double roll = 0;
};

struct Pose {
    Mat3 R = Mat3::Identity();
    Vec3 T = Vec3::Zero();

    static Pose fromEuler(const EulerDeg& angles, const Vec3& T);
    EulerDeg euler() const;

    // p_camera = R * p_head + T.
    Vec3 toCamera(const Vec3& pHead) const { return R * pHead + T; }
    Vec3 toHead(const Vec3& pCamera) const { return R.transpose() * (pCamera - T); }

    Pose inverse() const { return {R.transpose(), -(R.transpose() * T)}; }
    Pose operator*(const Pose& other) const { return {R * other.R, R * other.T + T}; }
};

// Rodrigues' formula: the rotation exp([w]x) of the rotation vector w (radians).
Mat3 expSO3(const Vec3& w);
// Its inverse for |angle| < pi.
Vec3 logSO3(const Mat3& R);
// The nearest rotation to a nearly orthonormal matrix (SVD), for keeping R orthonormal.
Mat3 orthonormalize(const Mat3& M);

}  // namespace am
