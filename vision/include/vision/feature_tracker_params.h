// The feature-point tracker's parameters (feature_tracker.h in vision/src, METHOD.md
// section 4), public because the tracker's parameters (tracker.h) embed them.
#pragma once

#include "core/result.h"
#include "vision/lk_params.h"

namespace am::vision {

// One Euro filter parameters (per feature point, on dv in head-frame mm).
struct OneEuroParams {
    double minCutoffHz = 1.0;  // cutoff of a still point                        [0.01, 30]
    double beta = 0.3;         // cutoff rise per mm/s of speed                 [0, 10]
    double dCutoffHz = 1.0;    // cutoff of the speed estimate                  [0.01, 30]
};

struct FeatureTrackerParams {
    LkParams lk = defaultLk();
    // The LK window in units of the outer-eye distance (clamped to 7..31 px): the window
    // follows the face's size in the picture. Small, because a feature's neighbourhood
    // does not move with it (the lip moves, the chin below it less): on the synthetic
    // expressions a 0.22 window followed 54 % of a mouth opening, 0.1 (7 px) 73 %.
    double windowShare = 0.1;  //                                         [0.05, 1]
    // Track from the first frame too while the pose is this near its initial one (0: off).
    double anchorNearDeg = 20;  //                                         [0, 45]
    // The anchored result is taken when it lies this near the tracked one (px).
    double anchorAgreePx = 4.0;  //                                         [0.1, 20]
    // How far each feature can move, as a multiple of a face's range of motion (eye corners
    // and nose 6 % of the outer-eye distance, lids 12 %, brows 15 %, mouth corners 25 %,
    // upper lip 20 %, lower lip 45 %): a |dv| beyond it is an outlier.
    double maxDvScale = 1.0;  //                                         [0.2, 5]
    // Track on frames whose brightness is matched to the first frame's (a gain from the
    // feature points' surroundings): LK compares raw grey levels, so a light change reads
    // as motion, and the first frame's view could never be taken again once it came.
    bool matchBrightness = true;
    // A point whose surface (an average face's normal there) is seen more obliquely than
    // this is re-found from its neighbours instead of tracked.
    double maxViewAngleDeg = 75;  //                                         [30, 90]
    OneEuroParams smoothing;
    bool smooth = true;
    // Take the head pose's remaining error out of dv, from the points an expression hardly
    // moves (eye corners, nose tip).
    bool stabilise = true;

    static LkParams defaultLk() {
        LkParams p;
        p.maxLevel = 2;
        p.forwardBackward = true;
        p.fbThreshold = 1.0f;
        p.maxResidual = 40;
        return p;
    }
};

// Fail naming the first field outside its range (in brackets above) and the range:
// "features: windowShare 2 outside 0.05..1", "features: lk: windowSize 3 outside 5..63".
Status validate(const OneEuroParams& params);
Status validate(const FeatureTrackerParams& params);

}  // namespace am::vision
