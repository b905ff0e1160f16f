// The tracker stage: SEARCH -> TRACK -> LOST per frame (METHOD.md sections 1, 3, 4).
//
// Takes the camera image as planar YUV views and returns the frame's TrackResult. It owns
// every buffer it needs, so process() allocates nothing once warmed up.
//
// Today the SEARCH state is built: the face detector runs on every detectEvery-th frame
// and the result carries the face box and its score. The head-pose stage that turns a
// found face into TRACK is not built yet, so the state stays SEARCH (face.w > 0 says a
// face was found); nothing is guessed.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/result.h"
#include "vision/face_detector.h"
#include "vision/track_result.h"
#include "vision/yuv.h"

namespace am::vision {

struct TrackerParams {
    double focalPx = 500;        // camera focal length in pixels      [50, 10000]
    double headRadiusMm = 80;    // cylinder radius of the head model   [40, 150]
    int detectEvery = 3;         // in SEARCH, run the detector on every Nth frame [1, 30]
    DetectorParams detector;
};

class Tracker {
public:
    // Loads the trained skin table and eigenfaces from assetsDir (skin_ht.bin,
    // eigenfaces.bin); fails naming the file and the reason.
    static Result<std::unique_ptr<Tracker>> create(const std::string& assetsDir,
                                                   const TrackerParams& params);

    const TrackResult& process(const YuvView& frame, uint64_t sequence);

    // The button: take the face template again from the next frame.
    void requestReinit() { reinit_ = true; }
    const TrackerParams& params() const { return params_; }

private:
    Tracker(const TrackerParams& params, FaceDetector detector)
        : params_(params), detector_(std::move(detector)) {}

    TrackerParams params_;
    FaceDetector detector_;
    TrackResult result_;
    uint64_t framesInSearch_ = 0;
    bool reinit_ = false;
};

}  // namespace am::vision
