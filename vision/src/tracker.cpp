#include "vision/tracker.h"

#include <algorithm>
#include <cmath>

namespace am::vision {
namespace {

HeadPoseParams headPoseParams(const TrackerParams& p) {
    HeadPoseParams h = p.headPose;
    h.focalPx = p.focalPx;
    h.radiusMm = p.headRadiusMm;
    return h;
}

}  // namespace

Result<std::unique_ptr<Tracker>> Tracker::create(const std::string& assetsDir,
                                                 const TrackerParams& params) {
    auto detector = FaceDetector::load(assetsDir + "/skin_ht.bin", assetsDir + "/eigenfaces.bin",
                                       params.detector);
    if (!detector) return Error{"tracker: " + detector.error()};
    return std::unique_ptr<Tracker>(new Tracker(params, std::move(*detector)));
}

Tracker::Tracker(const TrackerParams& params, FaceDetector detector)
    : params_(params), detector_(std::move(detector)), head_(headPoseParams(params)) {
    pyramidParams_.maxLevel = std::max(0, head_.params().levels - 1);
    pyramidParams_.gradients = true;
}

void Tracker::setFocalPx(double focalPx) {
    params_.focalPx = focalPx;
    head_ = HeadPoseTracker(headPoseParams(params_));
}

const TrackResult& Tracker::process(const YuvView& frame, uint64_t sequence) {
    if (reinit_) {
        reinit_ = false;
        head_.reset();
        result_ = TrackResult{};
        framesInSearch_ = 0;
    }
    result_.captureUs = frame.timestampUs;
    result_.sequence = sequence;
    result_.lostReason = "";
    if (head_.initialised()) {
        if (Status st = pyramid_.build(frame.y, pyramidParams_); !st) {
            head_.reset();
            result_.state = TrackState::Lost;
            result_.lostReason = "empty frame";
            framesInSearch_ = 0;
            return result_;
        }
        track();
    } else {
        search(frame);
    }
    return result_;
}

void Tracker::search(const YuvView& frame) {
    result_.state = TrackState::Search;
    // The detector is the expensive part of SEARCH: run it on every detectEvery-th frame
    // and keep its last answer in between.
    if (framesInSearch_++ % static_cast<uint64_t>(params_.detectEvery) != 0) return;
    const auto found = detector_.detectBest(frame);
    if (!found) {
        result_.face = Box{};
        result_.confidence = 0;
        return;
    }
    result_.face = found->box;
    result_.confidence = found->score;
    // Start the head model on this frame: the face is taken as frontal (R = I).
    if (!pyramid_.build(frame.y, pyramidParams_)) return;
    if (!head_.init(pyramid_, found->box)) return;
    initBox_ = found->box;
    initT_ = head_.pose().T;
    result_.state = TrackState::Track;
    result_.pose = head_.pose();
}

void Tracker::track() {
    const PoseUpdate update = head_.track(pyramid_);
    if (!update.tracked) {
        head_.reset();
        result_.state = TrackState::Lost;
        result_.lostReason = toString(update.reason);
        result_.confidence = 0;
        framesInSearch_ = 0;  // the detector runs on the next frame
        return;
    }
    result_.state = TrackState::Track;
    result_.pose = head_.pose();
    result_.face = projectedBox();
    result_.confidence = static_cast<float>(std::clamp(update.correlation, 0.0, 1.0));
}

Box Tracker::projectedBox() const {
    const Vec3& T = head_.pose().T;
    const Vec3& T0 = initT_;
    if (T.z() <= 1 || T0.z() <= 1) return initBox_;
    const double f = head_.params().focalPx;
    const double scale = T0.z() / T.z();
    const double dx = f * (T.x() / T.z() - T0.x() / T0.z());
    const double dy = f * (T.y() / T.z() - T0.y() / T0.z());
    const double cx = initBox_.x + 0.5 * initBox_.w + dx, cy = initBox_.y + 0.5 * initBox_.h + dy;
    const double w = initBox_.w * scale, h = initBox_.h * scale;
    return Box{static_cast<int>(std::lround(cx - 0.5 * w)), static_cast<int>(std::lround(cy - 0.5 * h)),
               static_cast<int>(std::lround(w)), static_cast<int>(std::lround(h))};
}

}  // namespace am::vision
