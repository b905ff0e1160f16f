// The synthetic camera's scenario file (ARCHITECTURE.md, "Synthetic scenario (TOML)"):
//
//   texture = "face.jpg"        # a face photo, relative to this file
//   landmarks = "face.pts"      # its 68 iBUG points
//   width = 320                 # 16 .. 4096, even
//   height = 240
//   fps = 15                    # 1 .. 240
//   focal_px = 300              # 10 .. 100000
//   [[key]]
//   t_s = 0.0                   # strictly increasing
//   yaw_deg = 0.0               # -180 .. 180, likewise pitch_deg, roll_deg
//   tx_mm = 0.0                 # -5000 .. 5000, likewise ty_mm; tz_mm 50 .. 10000
//   mouth_open = 0.0            # optional 0..1: mouth_open, smile, brows_up, eyes_closed
//   light = 1.0                 # optional gain 0 .. 4
//   [[visitor]]                 # optional: another head, with its own photo and keys
//   texture = "other.jpg"
//   landmarks = "other.pts"
//   [[visitor.key]]             # as [[key]]; at least two
//   t_s = 2.0                   # in the clip's time: the visitor is in the picture from
//                               # its first key's t_s to its last's (arrives, leaves)
//
// A key's pose and expression fields are optional: a missing one keeps the previous key's
// value (the first key's defaults: angles and tx, ty 0, tz_mm 600, expressions 0, light 1).
// Between keys every value is interpolated linearly (the Euler angles too: fine for the
// moderate, one- or two-axis motions of test scenarios). The clip runs from t = 0 to the
// last key: frame n is at n / fps, and there are floor(last t_s * fps) frames. The first
// head is in every frame (it leaves by moving out of the picture); a visitor only within its
// keys' span, which may end after the clip. Heads hide each other by depth.
#pragma once

#include <string>
#include <vector>

#include "core/result.h"

namespace am::hal {

struct ScenarioState {
    double yawDeg = 0, pitchDeg = 0, rollDeg = 0;
    double txMm = 0, tyMm = 0, tzMm = 600;
    double mouthOpen = 0, smile = 0, browsUp = 0, eyesClosed = 0;
    double light = 1;
};

struct ScenarioKey {
    double tS = 0;
    ScenarioState state;
};

// The interpolated state of `keys` at time t (clamped to the keys' span).
ScenarioState interpolate(const std::vector<ScenarioKey>& keys, double tS);

// A [[visitor]]: another head, in the picture over its keys' span.
struct ScenarioVisitor {
    std::string texture, landmarks;      // resolved against the file's folder
    std::string textureAt, landmarksAt;  // "file:line" of those keys, for messages
    std::vector<ScenarioKey> keys;

    bool presentAt(double tS) const { return tS >= keys.front().tS && tS <= keys.back().tS; }
    ScenarioState at(double tS) const { return interpolate(keys, tS); }
};

struct Scenario {
    std::string path;                    // the file, as given
    std::string texture;                 // resolved against the file's folder
    std::string landmarks;               // likewise
    std::string textureAt, landmarksAt;  // "file:line" of those keys, for messages
    int width = 0, height = 0;
    double fps = 0;
    double focalPx = 0;
    std::vector<ScenarioKey> keys;
    std::vector<ScenarioVisitor> visitors;

    double durationS() const { return keys.empty() ? 0 : keys.back().tS; }
    long frameCount() const;
    // The interpolated state at time t (clamped to the keys' span).
    ScenarioState at(double tS) const { return interpolate(keys, tS); }
};

// Parses `text` (named `source` in messages: "source:line: key 'x': reason").
Result<Scenario> parseScenario(const std::string& text, const std::string& source);
// Reads and parses a file; checks that the texture and landmarks exist.
Result<Scenario> loadScenario(const std::string& path);

}  // namespace am::hal
