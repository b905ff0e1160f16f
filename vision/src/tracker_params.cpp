// The ranges of TrackerParams (tracker.h), apart from the tracker so that tuning the tracker
// and changing a range do not touch the same file.
#include "param_table.h"
#include "vision/tracker.h"

namespace am::vision {
namespace {

using P = TrackerParams;
constexpr ParamRange<P> kTrackerRanges[] = {
    {"focalPx", &P::focalPx, 50, 10000},
    {"headRadiusMm", &P::headRadiusMm, 40, 150},
    {"detectEvery", &P::detectEvery, 1, 30},
    {"minEyeContrast", &P::minEyeContrast, 0, 1},
    {"maxStartDrift", &P::maxStartDrift, 0, 1},
    {"minTurnedStartDeg", &P::minTurnedStartDeg, 0, 90},
    {"maxStartYawDeg", &P::maxStartYawDeg, 0, 90},
    {"maxStartTiltDeg", &P::maxStartTiltDeg, 0, 90},
    {"landmarkIntervalMs", &P::landmarkIntervalMs, 0, 86'400'000},
    {"reregisterMaxYawDeg", &P::reregisterMaxYawDeg, 0, 90},
    {"reregisterMaxPitchDeg", &P::reregisterMaxPitchDeg, 0, 90},
    {"reregisterDeadbandDeg", &P::reregisterDeadbandDeg, 0, 45},
    {"reregisterGain", &P::reregisterGain, 0, 1},
    {"reregisterMaxStepDeg", &P::reregisterMaxStepDeg, 0, 45},
    {"reregisterMaxDrift", &P::reregisterMaxDrift, 0, 1},
    {"lostDisagreeDeg", &P::lostDisagreeDeg, 5, 180},
    {"keyframeReleaseDeg", &P::keyframeReleaseDeg, 0, 45},
    {"keyframeReleaseChecks", &P::keyframeReleaseChecks, 1, 100},
    {"takeoverCheckMs", &P::takeoverCheckMs, 0, 86'400'000},
    {"takeoverSizeRatio", &P::takeoverSizeRatio, 1, 10},
    {"takeoverAfterMs", &P::takeoverAfterMs, 0, 60'000},
};

}  // namespace

Status validate(const TrackerParams& params) {
    if (Status st = checkRanges<P>("tracker", params, kTrackerRanges); !st) return st;
    if (Status st = validate(params.detector); !st) return fail("tracker: " + st.error());
    // The head tracker takes its focal length and radius from the two above.
    HeadPoseParams head = params.headPose;
    head.focalPx = params.focalPx;
    head.radiusMm = params.headRadiusMm;
    if (Status st = validate(head); !st) return fail("tracker: " + st.error());
    if (Status st = validate(params.features); !st) return fail("tracker: " + st.error());
    return {};
}

}  // namespace am::vision
