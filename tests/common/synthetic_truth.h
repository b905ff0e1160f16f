// A synthetic camera scenario (tests/data/synthetic) run to its end: the luma of every frame
// and the camera's truth rows (--truth-csv columns), for the integration tests that score a
// tracking stage against the truth.
#pragma once

#include <unistd.h>

#include <array>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/frame.h"
#include "core/image.h"
#include "core/pose.h"
#include "hal/camera.h"
#include "test_data.h"
#include "vision/track_result.h"

namespace am::test {

struct TruthRow {
    bool inView = false;
    Pose pose;
    std::array<Eigen::Vector2d, kFeatureCount> points;
};

struct SyntheticRun {
    std::vector<GrayImage> frames;
    std::vector<TruthRow> truth;
    double focalPx = 0;
    double fps = 0;
    std::string error;  // empty on success
};

inline std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> out;
    size_t start = 0;
    for (;;) {
        const size_t c = line.find(',', start);
        out.push_back(line.substr(start, c - start));
        if (c == std::string::npos) return out;
        start = c + 1;
    }
}

// The truth rows of a --truth-csv file. Reading stops at the first malformed row (too few
// columns or a field that is not a number), so the caller's row count shows it.
inline std::vector<TruthRow> readTruth(const std::string& path) {
    std::vector<TruthRow> rows;
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // header
    constexpr size_t kColumns = 9 + 2 * kFeatureCount;
    while (std::getline(in, line)) {
        const auto c = splitCsv(line);
        if (c.size() < 3) break;
        TruthRow r;
        r.inView = c[2] == "TRACK";
        if (r.inView) {
            if (c.size() < kColumns) break;
            try {
                r.pose = Pose::fromEuler({std::stod(c[3]), std::stod(c[4]), std::stod(c[5])},
                                         Vec3(std::stod(c[6]), std::stod(c[7]), std::stod(c[8])));
                for (int k = 0; k < kFeatureCount; ++k)
                    r.points[static_cast<size_t>(k)] = {
                        std::stod(c[static_cast<size_t>(9 + 2 * k)]),
                        std::stod(c[static_cast<size_t>(10 + 2 * k)])};
            } catch (const std::exception&) {
                break;
            }
        }
        rows.push_back(r);
    }
    return rows;
}

// Runs tests/data/synthetic/NAME.toml through the synthetic camera.
inline SyntheticRun runSyntheticCamera(const std::string& name) {
    SyntheticRun run;
    // Its own folder: ctest runs tests in parallel processes, and two tests of one scenario
    // wrote and read the same truth file at once (a torn row crashed the reader).
    const std::string dir = scratchDir("synthetic-" + name + "-" + std::to_string(getpid()));
    hal::CameraConfig config;
    config.truthCsv = dir + "/truth.csv";
    auto cam = hal::openCamera("synthetic:" + dataPath("synthetic/" + name + ".toml"), config);
    if (!cam) return run.error = cam.error(), run;
    if (auto s = (*cam)->start(); !s) return run.error = s.error(), run;
    run.focalPx = (*cam)->info().focalPx;
    run.fps = (*cam)->info().fps;
    // Luma of every frame first: the truth file is complete once the camera stops.
    for (;;) {
        FrameRef f;
        const hal::CaptureStatus st = (*cam)->capture(f, 5000);
        if (st == hal::CaptureStatus::EndOfStream) break;
        if (st != hal::CaptureStatus::Ok) return run.error = (*cam)->error(), run;
        GrayImage y;
        extractLuma(*f, y);
        run.frames.push_back(std::move(y));
    }
    (*cam)->stop();
    cam->reset();
    run.truth = readTruth(config.truthCsv);
    if (run.truth.size() != run.frames.size()) run.error = "truth rows != frames";
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    return run;
}

// The face box a detector trained on the 68-point boxes gives (jaw to jaw, brows to chin),
// from the truth's points of a frontal face: 1.55 outer-eye distances wide, centred on the
// eyes across and on the nose tip down.
inline vision::Box faceBox(const TruthRow& t) {
    const auto& p = t.points;
    const Eigen::Vector2d r = p[static_cast<size_t>(Feature::REyeOuter)];
    const Eigen::Vector2d l = p[static_cast<size_t>(Feature::LEyeOuter)];
    const Eigen::Vector2d nose = p[static_cast<size_t>(Feature::NoseTip)];
    const double w = 1.55 * (l - r).norm(), h = 1.1 * w;
    const double cx = 0.5 * (r.x() + l.x()), cy = nose.y();
    return {static_cast<int>(std::lround(cx - w / 2)), static_cast<int>(std::lround(cy - h / 2)),
            static_cast<int>(std::lround(w)), static_cast<int>(std::lround(h))};
}

}  // namespace am::test
