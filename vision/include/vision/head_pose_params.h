// The cylinder head tracker's parameters (head_pose.h in vision/src, METHOD.md section 3),
// public because the tracker's parameters (tracker.h) embed them.
#pragma once

#include "core/result.h"

namespace am::vision {

struct HeadPoseParams {
    double focalPx = 500;     // focal length at pyramid level 0       [50, 10000]
    double cx = -1, cy = -1;  // principal point; -1: the image centre
    double radiusMm = 80;     // cylinder half width (radius across)     [40, 150]
    // The cylinder's depth (front to axis) over its half width. A face is not round: its
    // centre (eyes, nose, mouth) sits far in front of the axis it turns about, while its
    // outline barely moves as it turns. A circular cylinder fitted to the face's width
    // therefore predicts too little parallax between centre and sides, and the tracker
    // made up for it with yaw (1.5x too much on the synthetic head); 1.6 measured best.
    double depthRatio = 1.6;  //                                         [1, 2.5]
    // The share of the cylinder's width that the face box spans. The box (the 68 landmarks'
    // box, jaw to jaw) is wider than the part of the face that moves like a cylinder, so
    // the cylinder is fitted narrower than the box: the template then holds the eyes,
    // nose and mouth, not the cheeks' edge against the background (measured 1.3..1.6).
    double faceWidthShare = 1.45;  //                                         [0.5, 2]
    double faceHalfAngleDeg = 60;  // the template spans this far around the front [20, 89]
    int gridStep = 3;              // template spacing in level-0 pixels      [1, 8]
    int maxPoints = 2500;          // template points at most                 [100, 20000]
    int levels = 3;                // pyramid levels used, coarse to fine     [1, 5]
    int iterations = 10;           // Gauss-Newton iterations per level       [1, 50]
    // A level's iterations stop once a step turns the head less than stepTolDeg and moves it
    // less than stepTolMm at level 0, twice that per coarser level (its pixels are twice as
    // large). A hundredth of a degree is far below the pose's own error and about a
    // thousandth of a pixel at the face's edge.
    double stepTolDeg = 0.006;  //                                         [0, 1]
    double stepTolMm = 0.02;    //                                         [0, 10]
    double huberSigmas = 1.5;   // Huber threshold in robust sigmas        [0.5, 5]
    // Points seen more obliquely than this are dropped; the others are weighted by the root
    // of the cosine. The cylinder's oblique parts are not oblique on a face: turned 45 deg,
    // its eye, nose and cheek on the far side are where the cylinder is seen at 60..85 deg,
    // and they hold most of the texture left in view. Dropped beyond 70 deg and the rest
    // weighted by the cosine itself, the yaw error of slow turns was 2.4 deg; now 0.8
    // (docs/head-pose.md).
    double maxNormalAngleDeg = 89;  //                                         [30, 89]
    // The brightness match and the LOST statistics (inliers, residual, likeness) are taken
    // over the points seen within this angle only (see head_pose.cpp).
    double coreNormalAngleDeg = 70;  //                                       [30, 89]
    double minInlierShare = 0.4;     // fewer inliers (|r| < 12 grey) than this: LOST [0, 1]
    double maxResidualGrey = 28;     // mean |residual| above this: LOST        [1, 255]
    double minVisibleShare = 0.5;    // fewer template points in view: LOST     [0, 1]
    double minCorrelation = 0.6;     // template/image correlation below: LOST  [0, 1]
    // Register against the start's key frame this near; it pulls the pose back from this far.
    // A wider basin converges to wrong minima on fast turns. One key frame: further ones
    // would be stored at estimated poses and keep those poses' error (docs/head-pose.md).
    double keyframeNearDeg = 20;  //                                         [0, 45]
    double maxKeyframeStepDeg =
        2;  // a key frame moves the pose at most this much a frame [0.1, 45]
    // The key frame's registration starts at the dynamic template's result, a few tenths of
    // a degree off, so it runs on the finest levels only: coarser ones add nothing there but
    // the chance of another minimum.
    int keyframeLevels = 1;  // pyramid levels of the key frame's registration [1, 5]
};

// Fails naming the first field outside its range (the ranges in brackets above) and the
// range: "head pose: levels 7 outside 1..5".
Status validate(const HeadPoseParams& params);

}  // namespace am::vision
