#include "vision/track_result.h"

namespace am::vision {

const char* toString(TrackState state) {
    switch (state) {
        case TrackState::Search:
            return "SEARCH";
        case TrackState::Track:
            return "TRACK";
        case TrackState::Lost:
            return "LOST";
    }
    return "?";
}

}  // namespace am::vision
