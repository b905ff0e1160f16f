// Time per frame of the head-pose update (cylinder head model registration) at 640x480 on
// a textured cylinder whose face box is about 117 px wide (the head 600 mm from a camera
// with f = 500 px), alternating between two poses 3 degrees apart so that every call
// registers a real motion. "pose_step" is the registration alone on prebuilt pyramids,
// "pose_step_with_pyramid" includes building the frame's pyramid with gradients.
#include <benchmark/benchmark.h>

#include "cylinder_scene.h"
#include "head_pose.h"

namespace {

using namespace am;
constexpr double kF = test::CylinderPair::kF;

using Fixture = test::CylinderPair;

Fixture& fixture() {
    static Fixture f;
    return f;
}

vision::HeadPoseParams params() {
    vision::HeadPoseParams p;
    p.focalPx = kF;
    return p;
}

void BM_PoseStep(benchmark::State& state) {
    Fixture& f = fixture();
    vision::HeadPoseTracker tracker(params());
    if (!tracker.init(f.pa, f.box())) state.SkipWithError("init failed");
    bool toB = true;
    int points = 0;
    for (auto _ : state) {
        const vision::PoseUpdate u = tracker.track(toB ? f.pb : f.pa);
        if (!u.tracked) state.SkipWithError("lost");
        toB = !toB;
        points = u.points;
        benchmark::DoNotOptimize(u);
    }
    state.counters["points"] = points;
}
BENCHMARK(BM_PoseStep)->Name("pose_step/640x480/face117")->Unit(benchmark::kMillisecond);

void BM_PoseStepWithPyramid(benchmark::State& state) {
    Fixture& f = fixture();
    vision::HeadPoseTracker tracker(params());
    if (!tracker.init(f.pa, f.box())) state.SkipWithError("init failed");
    vision::Pyramid pyramid;
    vision::PyramidParams p;
    p.gradients = true;
    bool toB = true;
    for (auto _ : state) {
        (void)pyramid.build((toB ? f.b : f.a).view(), p);
        const vision::PoseUpdate u = tracker.track(pyramid);
        if (!u.tracked) state.SkipWithError("lost");
        toB = !toB;
        benchmark::DoNotOptimize(u);
    }
}
BENCHMARK(BM_PoseStepWithPyramid)
    ->Name("pose_step_with_pyramid/640x480/face117")
    ->Unit(benchmark::kMillisecond);

}  // namespace
