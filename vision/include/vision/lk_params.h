// The sparse LK tracker's parameters (lk.h in vision/src), public because the feature
// tracker's parameters (feature_tracker_params.h) embed them.
#pragma once

#include "core/result.h"

namespace am::vision {

struct LkParams {
    // Window side in pixels at every level. Default 21 (OpenCV's default), range 5..63.
    int windowSize = 21;
    // Coarsest pyramid level used (OpenCV's maxLevel; 3 means 4 levels). Default 3, range 0..7;
    // also limited by the levels the pyramids have.
    int maxLevel = 3;
    // Gauss-Newton iterations per level at most. Default 30 (OpenCV's), range 1..100.
    int maxIterations = 30;
    // Stop iterating when the step is shorter than this, in pixels of the level.
    // Default 0.01 (OpenCV's), range 0.001..0.5.
    float epsilon = 0.01f;
    // A window whose smaller eigenvalue of G / N (N window pixels), in (grey levels / pixel)^2,
    // is below this is untextured (LkStatus::Untextured). Default 0.1 (OpenCV's minEigThreshold
    // 1e-4 is 0.1024 in these units), range 0..1000; raise it to drop weakly textured points.
    float minEigen = 0.1f;
    // Track each point back from the next frame and reject it if it does not return within
    // fbThreshold pixels (LkStatus::FailedBackward). Default off (it doubles the cost).
    bool forwardBackward = false;
    // Forward-backward tolerance in level-0 pixels. Default 0.5, range 0.05..5.
    float fbThreshold = 0.5f;
    // After the translation converges at level 0, refine each point with an affine window
    // model (6 parameters, inverse compositional): removes the bias of rotating or scaling
    // windows (tilting heads) at about 4x the time per point. Default off (OpenCV's model).
    // The residual is still that of the translated window.
    bool affine = false;
    // A point whose mean absolute residual (grey levels per pixel) at level 0 exceeds this is
    // rejected (LkStatus::LargeResidual). Default 0 = no limit, range 0..255 (20..40 typical).
    float maxResidual = 0.f;
};

// Fails naming the first field outside its range and the range ("lk: windowSize 3 outside
// 5..63").
Status validate(const LkParams& params);

}  // namespace am::vision
