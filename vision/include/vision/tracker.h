// The tracker stage: SEARCH -> TRACK -> LOST per frame (METHOD.md sections 1, 3, 4).
//
// Takes the camera image as planar YUV views and returns the frame's TrackResult. It owns
// every buffer it needs, so process() allocates nothing once warmed up.
//
// SEARCH: the face detector runs on every detectEvery-th frame. A face found starts the
// cylinder head tracker on that frame (taken as frontal), and the state is TRACK from that
// frame on: each frame the pose is registered on the frame's pyramid, the detector does not
// run. When registration fails the frame is LOST with the reason, and the next frame is
// back in SEARCH with the detector. The feature points (METHOD.md section 4) are not built
// yet: their confidence stays 0.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/result.h"
#include "vision/face_detector.h"
#include "vision/head_pose.h"
#include "vision/pyramid.h"
#include "vision/track_result.h"
#include "vision/yuv.h"

namespace am::vision {

struct TrackerParams {
    double focalPx = 500;        // camera focal length in pixels      [50, 10000]
    double headRadiusMm = 80;    // cylinder radius of the head model   [40, 150]
    int detectEvery = 3;         // in SEARCH, run the detector on every Nth frame [1, 30]
    DetectorParams detector;
    HeadPoseParams headPose;     // focalPx and radiusMm are taken from the two above
};

class Tracker {
public:
    // Loads the trained skin table and eigenfaces from assetsDir (skin_ht.bin,
    // eigenfaces.bin); fails naming the file and the reason.
    static Result<std::unique_ptr<Tracker>> create(const std::string& assetsDir,
                                                   const TrackerParams& params);

    const TrackResult& process(const YuvView& frame, uint64_t sequence);

    // The button: forget the face and take its template again, from the next frame the
    // detector finds it in (the detector runs on that next frame).
    void requestReinit() { reinit_ = true; }
    const TrackerParams& params() const { return params_; }
    // The camera's focal length, when the camera knows it better than the config (before
    // the first frame: it re-makes the head tracker's buffers).
    void setFocalPx(double focalPx);

private:
    Tracker(const TrackerParams& params, FaceDetector detector);

    void search(const YuvView& frame);
    void track();
    // The face box of the tracked head: the initial box moved and scaled with the head's
    // projected centre and depth.
    Box projectedBox() const;
    // The detector's box narrowed to the face's skin at cheek height (see tracker.cpp).
    Box fitToSkin(const Box& box, int frameWidth) const;

    TrackerParams params_;
    FaceDetector detector_;
    Pyramid pyramid_;
    PyramidParams pyramidParams_;
    HeadPoseTracker head_;
    Box initBox_;
    Vec3 initT_ = Vec3::Zero();
    TrackResult result_;
    uint64_t framesInSearch_ = 0;
    bool reinit_ = false;
};

}  // namespace am::vision
