// Vision time per tracked frame, the whole tracker stage (Tracker::process: pyramid, head
// pose, the landmark checks of re-registration every ~90 ms, feature points) on a real
// 640x480 clip: the first 120 frames of tests/data/independent_clips/savage.mp4 (a face
// about 150 px wide turning to 35 deg), played forwards then backwards so that the motion
// never jumps, at the clip's 30 fps time stamps. "landmark_checks" is the same with the
// re-registration's landmark fits off (landmarkIntervalMs beyond the run): their cost is the
// difference. "all_iterations" is the tracker with a step tolerance too small to stop the
// Gauss-Newton early, so that it runs every level's 10 iterations (the peer of the early stop).
// "no_takeover_checks" is the tracker without the new-visitor detector run every 250 ms
// (TrackerParams::takeoverCheckMs 0): its cost is the difference to the first.
// "savage_grey" is the same clip without colour (a mono or IR camera): its tracked frames
// also keep the motion map, and its takeover checks search where the video moves.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "clip_frames.h"
#include "vision/tracker.h"

namespace {

using namespace am;

// The clip's first 120 frames, read once.
const std::vector<vision::Yuv420Image>& clip(std::string& error) {
    static std::string readError;
    static const std::vector<vision::Yuv420Image> frames = test::readClip(
        std::string("file:") + AM_TEST_DATA_DIR + "/independent_clips/savage.mp4?pace=consumer",
        readError, 120);
    error = frames.size() == 120 ? "" : "cannot read 120 frames of the clip: " + readError;
    return frames;
}

// The same frames with their chroma set to 128.
const std::vector<vision::Yuv420Image>& greyClip(std::string& error) {
    const std::vector<vision::Yuv420Image>& colour = clip(error);
    static const std::vector<vision::Yuv420Image> frames = [&] {
        std::vector<vision::Yuv420Image> grey = colour;
        for (vision::Yuv420Image& f : grey) {
            f.u.fill(128);
            f.v.fill(128);
        }
        return grey;
    }();
    return frames;
}

void run(benchmark::State& state, bool landmarkChecks, bool allIterations = false,
         bool takeoverChecks = true, bool grey = false) {
    std::string error;
    const std::vector<vision::Yuv420Image>& frames = grey ? greyClip(error) : clip(error);
    if (!error.empty()) return state.SkipWithError(error.c_str());
    vision::TrackerParams params;
    params.focalPx = 600;
    if (!landmarkChecks) params.landmarkIntervalMs = 10000000;
    if (allIterations) params.headPose.stepTolDeg = params.headPose.stepTolMm = 1e-6;
    if (!takeoverChecks) params.takeoverCheckMs = 0;
    auto tracker = vision::Tracker::create(AM_SOURCE_DIR "/assets", params);
    if (!tracker) return state.SkipWithError(tracker.error().c_str());
    const int n = static_cast<int>(frames.size());
    uint64_t seq = 0;
    int tracked = 0;
    for (auto _ : state) {
        // 0, 1, ..., n-1, n-2, ..., 1, 0, 1, ...
        const int k = static_cast<int>(seq % static_cast<uint64_t>(2 * n - 2));
        const size_t i = static_cast<size_t>(k < n ? k : 2 * n - 2 - k);
        vision::YuvView view = frames[i].view();
        view.timestampUs = static_cast<int64_t>(seq) * 33333;
        const vision::TrackResult& r = (*tracker)->process(view, seq++);
        tracked += r.state == vision::TrackState::Track;
        benchmark::DoNotOptimize(r);
    }
    state.counters["tracked_share"] = static_cast<double>(tracked) / static_cast<double>(seq);
}

void BM_Tracker(benchmark::State& state) {
    run(state, true);
}
void BM_TrackerNoLandmarkChecks(benchmark::State& state) {
    run(state, false);
}
void BM_TrackerAllIterations(benchmark::State& state) {
    run(state, true, true);
}
void BM_TrackerNoTakeoverChecks(benchmark::State& state) {
    run(state, true, false, false);
}
void BM_TrackerGrey(benchmark::State& state) {
    run(state, true, false, true, true);
}
void BM_TrackerGreyNoTakeoverChecks(benchmark::State& state) {
    run(state, true, false, false, true);
}
BENCHMARK(BM_Tracker)
    ->Name("tracker/640x480/savage")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(720);
BENCHMARK(BM_TrackerNoLandmarkChecks)
    ->Name("tracker/640x480/savage/no_landmark_checks")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(720);
BENCHMARK(BM_TrackerAllIterations)
    ->Name("tracker/640x480/savage/all_iterations")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(720);
BENCHMARK(BM_TrackerNoTakeoverChecks)
    ->Name("tracker/640x480/savage/no_takeover_checks")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(720);
BENCHMARK(BM_TrackerGrey)
    ->Name("tracker/640x480/savage_grey")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(720);
BENCHMARK(BM_TrackerGreyNoTakeoverChecks)
    ->Name("tracker/640x480/savage_grey/no_takeover_checks")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(720);

}  // namespace
