// The tracker stage: SEARCH -> TRACK -> LOST per frame (METHOD.md sections 1, 3, 4).
//
// Takes the camera image as planar YUV views and returns the frame's TrackResult. It owns
// every buffer it needs, so process() allocates nothing once warmed up. Stages that are
// not built yet leave the tracker in SEARCH: it then reports no face rather than a guess.
#pragma once

#include <cstdint>

#include "vision/track_result.h"
#include "vision/yuv.h"

namespace am::vision {

struct TrackerParams {
    double focalPx = 500;        // camera focal length in pixels      [50, 10000]
    double headRadiusMm = 80;    // cylinder radius of the head model   [40, 150]
    int detectEvery = 3;         // in SEARCH, run the detector on every Nth frame [1, 30]
};

class Tracker {
public:
    explicit Tracker(const TrackerParams& params) : params_(params) {}

    const TrackResult& process(const YuvView& frame, uint64_t sequence);

    // The button: take the face template again from the next frame.
    void requestReinit() { reinit_ = true; }
    const TrackerParams& params() const { return params_; }

private:
    TrackerParams params_;
    TrackResult result_;
    bool reinit_ = false;
};

}  // namespace am::vision
