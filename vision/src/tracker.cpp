#include "vision/tracker.h"

namespace am::vision {

const TrackResult& Tracker::process(const YuvView& frame, uint64_t sequence) {
    if (reinit_) {
        reinit_ = false;
        result_ = TrackResult{};
    }
    // No face detector is wired in yet: the tracker stays in SEARCH and says so.
    result_.state = TrackState::Search;
    result_.captureUs = frame.timestampUs;
    result_.sequence = sequence;
    return result_;
}

}  // namespace am::vision
