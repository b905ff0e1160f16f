// Time per frame of the feature points (vision/src/feature_tracker.h): the brightness-matched
// copy of the frame and its pyramid, LK of the 17 points from the last frame (and from the
// first while near it), back-projection, stabilisation, dv and smoothing, at 640x480 on the
// textured cylinder of bench_head_pose (face box 117 px, outer eye corners 75 px apart),
// alternating between two poses 3 degrees apart so that every call tracks a real motion. The head
// pose is registered before each timed call and is not part of the time (bench_head_pose measures
// it). Variants: translation LK (the default) and the affine window.
#include <benchmark/benchmark.h>

#include "cylinder_scene.h"
#include "feature_tracker.h"
#include "head_pose.h"

namespace {

using namespace am;
constexpr double kF = test::CylinderPair::kF;

test::CylinderPair& fixture() {
    static test::CylinderPair f;
    return f;
}

void featureStep(benchmark::State& state, bool affine) {
    test::CylinderPair& f = fixture();
    vision::HeadPoseParams hp;
    hp.focalPx = kF;
    vision::HeadPoseTracker head(hp);
    vision::FeatureTrackerParams fp;
    fp.lk.affine = affine;
    vision::FeatureTracker features(fp);
    if (!head.init(f.pa, f.box()) || !features.init(f.pa, head, f.featurePoints())) {
        state.SkipWithError("init failed");
        return;
    }
    std::array<vision::FeaturePoint, kFeatureCount> out{};
    bool toB = true;
    int refound = 0;
    for (auto _ : state) {
        state.PauseTiming();
        const vision::Pyramid& prev = toB ? f.pa : f.pb;
        const vision::Pyramid& next = toB ? f.pb : f.pa;
        if (!head.track(next).tracked) state.SkipWithError("head lost");
        state.ResumeTiming();
        features.track(prev, next, head, 1.0 / 30, out);
        benchmark::DoNotOptimize(out);
        for (const auto s : features.status()) refound += s == vision::FeatureStatus::Refound;
        toB = !toB;
    }
    state.counters["refound_per_frame"] =
        benchmark::Counter(refound, benchmark::Counter::kAvgIterations);
}

void BM_FeatureStep(benchmark::State& state) {
    featureStep(state, false);
}
void BM_FeatureStepAffine(benchmark::State& state) {
    featureStep(state, true);
}
BENCHMARK(BM_FeatureStep)->Name("feature_step/640x480/17pts")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FeatureStepAffine)
    ->Name("feature_step_affine/640x480/17pts")
    ->Unit(benchmark::kMicrosecond);

}  // namespace
