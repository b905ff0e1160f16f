// The tracker stage: SEARCH -> TRACK -> LOST per frame (METHOD.md sections 1, 3, 4).
//
// Takes the camera image as planar YUV views and returns the frame's TrackResult. It owns
// every buffer it needs, so process() allocates nothing once warmed up.
//
// SEARCH: the face detector runs on every detectEvery-th frame. A face found starts the
// cylinder head tracker on that frame (at the pose of its fitted landmarks when they see it
// turned, else frontal), and the state is TRACK from that frame on: each frame the pose is
// registered on the frame's pyramid, the detector does not run, and every ~90 ms the
// landmarks are fitted again and re-register the model when the two disagree. When registration
// fails the frame is LOST with the reason, and the next frame is back in SEARCH with the detector.
// On the frame the head tracker starts, the 68 landmarks are fitted in the face box and the 17
// feature points start from them (METHOD.md section 4, vision/src/feature_tracker.h); from then on
// they are tracked each frame after the pose, and their dv is the expression. A face whose
// landmarks cannot be fitted is still tracked, its feature points with confidence 0.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/result.h"
#include "vision/face_detector.h"
#include "vision/feature_tracker_params.h"
#include "vision/head_pose_params.h"
#include "vision/track_result.h"
#include "vision/yuv.h"

namespace am::vision {

struct TrackerParams {
    double focalPx = 500;      // camera focal length in pixels      [50, 10000]
    double headRadiusMm = 80;  // cylinder radius of the head model   [40, 150]
    int detectEvery = 3;       // in SEARCH, run the detector on every Nth frame [1, 30]
    // A detection whose fitted landmarks show eyes less this much darker than the nose and
    // cheeks (a share of their grey) is not taken for a face (see vision::eyeContrast(): faces big
    // enough to track measured 0.071 and more, non-faces 0.035 and less).         [0, 1]
    double minEyeContrast = 0.05;
    // In a colour frame a start prefers a candidate whose landmarks settle: fitted in its box
    // (and in boxes 0.8 and 1.25 times as wide, about its centre), then again in each fit's
    // own box, until a refit moves the points by at most maxStartDrift of the box width (RMS,
    // as LandmarkDetector::fixedPointDrift), within six refits, with the settled fit's centre
    // in the candidate's box and its eyes dark (minEyeContrast). A face's fit settles in a
    // refit or two; one on a chin, a neck or a wall keeps wandering (docs/accuracy.md,
    // "A start where the landmarks settle").                                     [0, 1]
    double maxStartDrift = 0.01;
    // The start (METHOD.md section 3): a face whose landmark pose is turned at least
    // minTurnedStartDeg from frontal starts at that pose, within the limits below (the
    // cascade was trained on faces within about 30 deg of frontal); a nearer-frontal one
    // starts frontal in its box, as the seed does, with the landmarks' reading of that frame
    // taken as their frontal from then on.
    double minTurnedStartDeg = 15;  //                                 [0, 90]
    double maxStartYawDeg = 50;     //                                 [0, 90]
    double maxStartTiltDeg = 35;    // pitch and roll                  [0, 90]
    // Re-registration: in TRACK, the landmarks are fitted every landmarkIntervalMs where the
    // last fit was and their pose is compared with the model's. Where the landmarks see the
    // face near frontal (the yaw and pitch below: farther turned, the cascade's points
    // regress toward the frontal mean and the pose reads too little turn) and the two
    // disagree by more than the dead band, the model's yaw and roll are pulled toward the
    // landmarks' by `gain` of the difference, at most maxStep a time. Pitch stays the model's:
    // the landmarks' pitch depends on how the visitor's proportions depart from the mean
    // face's. They pull only from a fit that is a fixed point of the cascade (a refit moves
    // its points by at most reregisterMaxDrift of the box width, as maxStartDrift at a
    // start): a face turned beyond the cascade's near-frontal training can still read inside
    // the zone, and its fit keeps moving toward the frontal mean (docs/accuracy.md, "Pulled
    // only by settled landmarks"). Disagreeing by more than lostDisagreeDeg three checks
    // running is LOST.
    int landmarkIntervalMs = 90;         // (a day and more: never)    [0, 86400000]
    double reregisterMaxYawDeg = 15;     //                              [0, 90]
    double reregisterMaxPitchDeg = 20;   //                              [0, 90]
    double reregisterDeadbandDeg = 1.5;  //                              [0, 45]
    double reregisterGain = 0.15;        //                              [0, 1]
    double reregisterMaxStepDeg = 3;     //                              [0, 45]
    double reregisterMaxDrift = 0.01;    //                              [0, 1]
    double lostDisagreeDeg = 30;         //                              [5, 180]
    // Where the landmarks see the face near frontal and disagree with the model by more than
    // keyframeReleaseDeg that many checks running (about a third of a second), the model
    // stops registering against the start's key frame until a check agrees again: the key
    // frame's pose may be the wrong one, and it would pull the model back from the landmarks.
    double keyframeReleaseDeg = 3;  //                                  [0, 45]
    int keyframeReleaseChecks = 4;  //                                  [1, 100]
    // A new visitor takes over: in TRACK, every takeoverCheckMs (0: never) the detector looks
    // at the rest of the frame; a face apart from the tracked one, at about the same place for
    // takeoverAfterMs, whose fitted landmarks are a face's (minEyeContrast) and at least
    // takeoverSizeRatio times the tracked face's width (nearer the mirror), becomes the tracked
    // face. The rest of a colour frame is its skin; of a grey one, where the video moves (its
    // tracked frames keep the motion map for this), never a whole-frame scan, which is too
    // slow to run beside tracking.
    int takeoverCheckMs = 250;        //                                 [0, 86400000]
    double takeoverSizeRatio = 1.25;  //                                 [1, 10]
    int takeoverAfterMs = 1000;       //                                 [0, 60000]
    DetectorParams detector;
    HeadPoseParams headPose;  // focalPx and radiusMm are taken from the two above
    FeatureTrackerParams features;
};

// Fails naming the first field outside its range (in brackets above; the detector's, head
// tracker's and feature tracker's included) and the range: "tracker: detectEvery 0 outside
// 1..30", "tracker: head pose: levels 7 outside 1..5".
Status validate(const TrackerParams& params);

class Tracker {
public:
    // Loads the trained skin table, eigenfaces and landmark model from assetsDir
    // (skin_ht.bin, eigenfaces.bin, landmarks.bin); fails naming the file and the reason, or
    // the parameter (validate()).
    static Result<std::unique_ptr<Tracker>> create(const std::string& assetsDir,
                                                   const TrackerParams& params);
    ~Tracker();
    Tracker(const Tracker&) = delete;
    Tracker& operator=(const Tracker&) = delete;

    const TrackResult& process(const YuvView& frame, uint64_t sequence);

    // The button: forget the face and take its template again, from the next frame the
    // detector finds it in (the detector runs on that next frame).
    void requestReinit();
    const TrackerParams& params() const;
    // The camera's focal length, when the camera knows it better than the config (before
    // the first frame: it re-makes the head tracker's buffers).
    void setFocalPx(double focalPx);

private:
    // The detector, landmarks, head and feature trackers, pyramids and the state between
    // frames (tracker.cpp), allocated once by create().
    class Impl;
    explicit Tracker(std::unique_ptr<Impl> impl);

    std::unique_ptr<Impl> impl_;
};

}  // namespace am::vision
