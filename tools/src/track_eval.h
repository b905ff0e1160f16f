// Evaluation of a --track-csv against a --truth-csv (same columns, ARCHITECTURE.md): rows
// joined on `frame`, errors pooled over the frames both call TRACK. Relative (the default):
// both poses are made relative to the first frame both call TRACK (the head-pose
// literature's "first frame zeroed"), so a constant offset does not count. Absolute: the
// angles are compared as they are, so a visitor who walks in turned 20 deg and is tracked as
// frontal scores 20 deg.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/image.h"
#include "core/pose.h"
#include "core/result.h"

namespace am::tool {

struct TrackRow {
    long frame = 0;
    long long tUs = 0;
    std::string state;         // SEARCH, TRACK or LOST
    std::optional<Pose> pose;  // present when the pose columns are filled
    std::array<std::optional<std::array<double, 2>>, kFeatureCount> points{};
};

// Reads a track or truth CSV; fails with one line "PATH:LINE: what".
Result<std::vector<TrackRow>> readTrackCsv(const std::string& path);

struct AngleErrors {
    double yaw = 0, pitch = 0, roll = 0;
    double mean() const { return (yaw + pitch + roll) / 3; }
};

struct SeriesPoint {
    double tS = 0;
    bool tracked = false;      // the estimate is in TRACK on this frame
    EulerDeg truth, estimate;  // relative to the first compared frame, or absolute
};

struct EvalReport {
    long truthFrames = 0;
    long inViewFrames = 0;  // truth in TRACK: the face is in the picture
    long trackFrames = 0;   // rows in the track file
    long compared = 0;      // in view and tracked
    long lostFrames = 0;    // in view but the estimate said LOST
    AngleErrors mae;        // pooled over the compared frames, degrees
    AngleErrors maxError;
    AngleErrors firstTenth, lastTenth;   // MAE over the first and last tenth (drift)
    Vec3 translationMae = Vec3::Zero();  // mm, relative translation
    long pointSamples = 0;
    double pointMeanPx = 0;           // mean distance over every point present in both
    double pointNme = 0;              // the same, each normalised by the truth's outer-eye distance
    std::vector<SeriesPoint> series;  // one per frame in view, for the plot
};

enum class EvalMode { Relative, Absolute };

// Fails when the truth has no frame in view, or the track has none in TRACK among them (no
// figure to give: 0.000 everywhere would read as a perfect result).
Result<EvalReport> evaluate(const std::vector<TrackRow>& track, const std::vector<TrackRow>& truth,
                            EvalMode mode = EvalMode::Relative);

// The report as "name value" lines (the tool's output; stable for scripts).
std::string formatReport(const EvalReport& report);

// Yaw, pitch and roll against time, truth and estimate, one panel each.
RgbImage plotReport(const EvalReport& report, int width, int panelHeight);

}  // namespace am::tool
