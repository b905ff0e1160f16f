// The ranges of HeadPoseParams (vision/head_pose_params.h), apart from the tracker so that tuning
// the tracker and changing a range do not touch the same file.
#include "vision/head_pose_params.h"

#include "param_table.h"

namespace am::vision {
namespace {

using P = HeadPoseParams;
constexpr ParamRange<P> kHeadPoseRanges[] = {
    {"focalPx", &P::focalPx, 50, 10000},
    {"cx", &P::cx, -1, 100000},  // -1: the image centre
    {"cy", &P::cy, -1, 100000},
    {"radiusMm", &P::radiusMm, 40, 150},
    {"depthRatio", &P::depthRatio, 1, 2.5},
    {"faceWidthShare", &P::faceWidthShare, 0.5, 2},
    {"faceHalfAngleDeg", &P::faceHalfAngleDeg, 20, 89},
    {"gridStep", &P::gridStep, 1, 8},
    {"maxPoints", &P::maxPoints, 100, 20000},
    {"levels", &P::levels, 1, 5},
    {"iterations", &P::iterations, 1, 50},
    {"stepTolDeg", &P::stepTolDeg, 0, 1},
    {"stepTolMm", &P::stepTolMm, 0, 10},
    {"huberSigmas", &P::huberSigmas, 0.5, 5},
    {"maxNormalAngleDeg", &P::maxNormalAngleDeg, 30, 89},
    {"coreNormalAngleDeg", &P::coreNormalAngleDeg, 30, 89},
    {"minInlierShare", &P::minInlierShare, 0, 1},
    {"maxResidualGrey", &P::maxResidualGrey, 1, 255},
    {"minVisibleShare", &P::minVisibleShare, 0, 1},
    {"minCorrelation", &P::minCorrelation, 0, 1},
    {"keyframeNearDeg", &P::keyframeNearDeg, 0, 45},
    {"maxKeyframeStepDeg", &P::maxKeyframeStepDeg, 0.1, 45},
    {"keyframeLevels", &P::keyframeLevels, 1, 5},
};

}  // namespace

Status validate(const HeadPoseParams& params) {
    return checkRanges<HeadPoseParams>("head pose", params, kHeadPoseRanges);
}

}  // namespace am::vision
