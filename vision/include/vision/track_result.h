// What the tracker hands to the renderer for one frame.
#pragma once

#include <array>
#include <cstdint>

#include "core/features.h"
#include "core/pose.h"

namespace am::vision {

enum class TrackState : uint8_t {
    Search,  // looking for a face
    Track,   // face found, pose and features valid
    Lost,    // tracking failed on this frame; back to Search next
};

const char* toString(TrackState state);

struct Box {
    int x = 0, y = 0, w = 0, h = 0;
};

struct FeaturePoint {
    float x = 0, y = 0;  // image pixels
    // Expression displacement in the head frame, in mm of a face whose outer eye corners are
    // 90 mm apart (vision/src/feature_tracker.h), no z part.
    Vec3 dv = Vec3::Zero();
    float confidence = 0;  // 0: not tracked; 0.25: re-found from its neighbours; else 0.3..1
};

struct TrackResult {
    TrackState state = TrackState::Search;
    Box face;
    Pose pose;
    std::array<FeaturePoint, kFeatureCount> features{};
    float confidence = 0;
    const char* lostReason = "";  // static string, set with Lost
    // Set on the frame where another visitor took over from the tracked one (in TRACK both
    // before and after: TrackerParams::takeoverCheckMs).
    bool newVisitor = false;
    int64_t captureUs = 0;  // capture time of the frame this came from
    uint64_t sequence = 0;  // the frame's sequence number
};

}  // namespace am::vision
