// Time per frame of the head-pose update (cylinder head model registration) at 640x480 on
// a textured cylinder whose face box is about 117 px wide (the head 600 mm from a camera
// with f = 500 px), alternating between two poses 3 degrees apart so that every call
// registers a real motion. "pose_step" is the registration alone on prebuilt pyramids,
// "pose_step_with_pyramid" includes building the frame's pyramid with gradients.
#include <benchmark/benchmark.h>

#include "cylinder_scene.h"
#include "vision/head_pose.h"

namespace {

using namespace am;
constexpr int kW = 640, kH = 480;
constexpr double kF = 500;

struct Fixture {
    GrayImage a, b;
    vision::Pyramid pa, pb;
    Fixture() {
        const Vec3 T(0, 0, 600);
        a = test::renderCylinder({Pose::fromEuler({0, 0, 0}, T)}, kW, kH, kF, 80);
        b = test::renderCylinder({Pose::fromEuler({3, -2, 1}, T + Vec3(3, -2, 5))}, kW, kH, kF, 80);
        vision::PyramidParams p;
        p.gradients = true;
        (void)pa.build(a.view(), p);
        (void)pb.build(b.view(), p);
    }
    vision::Box box() const {
        const int w = static_cast<int>(kF * 0.875 * 160 / 600);
        return {kW / 2 - w / 2, kH / 2 - w * 11 / 20, w, w * 11 / 10};
    }
};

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
    for (auto _ : state) {
        const vision::PoseUpdate u = tracker.track(toB ? f.pb : f.pa);
        if (!u.tracked) state.SkipWithError("lost");
        toB = !toB;
        benchmark::DoNotOptimize(u);
    }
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
BENCHMARK(BM_PoseStepWithPyramid)->Name("pose_step_with_pyramid/640x480/face117")->Unit(benchmark::kMillisecond);

}  // namespace
