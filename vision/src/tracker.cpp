#include "vision/tracker.h"

namespace am::vision {

Result<std::unique_ptr<Tracker>> Tracker::create(const std::string& assetsDir,
                                                 const TrackerParams& params) {
    auto detector = FaceDetector::load(assetsDir + "/skin_ht.bin", assetsDir + "/eigenfaces.bin",
                                       params.detector);
    if (!detector) return Error{"tracker: " + detector.error()};
    return std::unique_ptr<Tracker>(new Tracker(params, std::move(*detector)));
}

const TrackResult& Tracker::process(const YuvView& frame, uint64_t sequence) {
    if (reinit_) {
        reinit_ = false;
        result_ = TrackResult{};
        framesInSearch_ = 0;
    }
    result_.state = TrackState::Search;
    result_.captureUs = frame.timestampUs;
    result_.sequence = sequence;
    // The detector is the expensive part of SEARCH: run it on every detectEvery-th frame
    // and keep its last answer in between.
    if (framesInSearch_++ % static_cast<uint64_t>(params_.detectEvery) == 0) {
        if (const auto found = detector_.detectBest(frame)) {
            result_.face = found->box;
            result_.confidence = found->score;
        } else {
            result_.face = Box{};
            result_.confidence = 0;
        }
    }
    return result_;
}

}  // namespace am::vision
