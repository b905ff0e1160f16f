// Head pose from the 68 fitted landmarks: a perspective-n-point fit against a mean 3D face
// (METHOD.md section 3, initialisation). It gives the cylinder head model its starting pose,
// so a visitor who walks in turned starts turned, and it is the independent pose that the
// tracker re-registers against when the cylinder drifts.
//
//   LandmarkPose lp;
//   if (poseFromLandmarks(shape, focalPx, cx, cy, lp))
//       head.init(pyramid, lp.face, kMeanFaceSizeMm);
#pragma once

#include <Eigen/Core>
#include <array>

#include "core/pose.h"
#include "core/result.h"
#include "vision/landmarks.h"

namespace am::vision {

// The 68 iBUG points of the mean face in its head frame (mm; x toward the image's right and
// y down when the face looks at the camera, z away from it: the nose tip at z = -76). Taken
// from the MediaPipe canonical face mesh (assets/avatar/canonical_face_model.obj, Apache-2.0)
// through assets/avatar/ibug68_to_mediapipe.csv, as (10 x, -10 y, -10 z) of its cm.
extern const std::array<Eigen::Vector3f, 68> kMeanFace68;

// The mean face's 68-landmark box (jaw to jaw, brows to chin) in mm, and the head-frame point
// that the cylinder's axis passes through: the box's centre at the depth of the jaw's ends
// (iBUG 0 and 16), where the box's width is seen.
inline const Eigen::Vector2d kMeanFaceSizeMm{153.3, 145.1};
inline const Vec3 kMeanFaceCentreMm{0.0, 21.47, 9.92};

struct LandmarkPoseParams {
    int iterations = 12;        // Gauss-Newton iterations per start   [1, 50]
    double huberPx = 0.03;      // Huber threshold, share of the eye distance [0.005, 0.5]
    double maxRmsShare = 0.12;  // RMS reprojection error above this share of the eye
                                // distance: not a fit                 [0.01, 1]
};

// Fails naming the first field outside its range and the range:
// "landmark pose: iterations 0 outside 1..50".
Status validate(const LandmarkPoseParams& params);

struct LandmarkPose {
    Pose pose;         // the mean face's head frame in the camera frame (mm)
    Pose face;         // the same rotation, T moved to kMeanFaceCentreMm (head_pose.h init)
    double rmsPx = 0;  // RMS reprojection error of the points used
    double eyeDistancePx = 0;
};

// Fits R and T so that the mean face's points project onto the shape's (all but the jaw
// contour, whose points slide along the cheek's silhouette as the head turns), by Gauss-Newton
// with Huber weights from three starting yaws (-30, 0, +30 deg) or from `start` when given.
// Fails when no start converges below maxRmsShare, on a degenerate shape, or when the
// parameters do not validate().
Status poseFromLandmarks(const Shape68& shape, double focalPx, double cx, double cy,
                         LandmarkPose& out, const LandmarkPoseParams& params = {},
                         const Pose* start = nullptr);
// The same fit without the message, for per-frame use: false where poseFromLandmarks fails
// (out.rmsPx then holds the best start's RMS), and nothing allocated either way. The
// parameters are taken as they are (validate() them once).
bool fitLandmarkPose(const Shape68& shape, double focalPx, double cx, double cy, LandmarkPose& out,
                     const LandmarkPoseParams& params = {}, const Pose* start = nullptr);

}  // namespace am::vision
