// Time per frame of the feature points (vision/feature_tracker.h): LK of the 17 points
// from the last frame (and from the first while near it), back-projection, dv and
// smoothing, at 640x480 on the textured cylinder of bench_head_pose (face box 117 px, outer
// eye corners 75 px apart), alternating between two poses 3 degrees apart so that every
// call tracks a real motion. The head pose is registered before each timed call and is not
// part of the time (bench_head_pose measures it). Variants: translation LK (the default)
// and the affine window.
#include <benchmark/benchmark.h>

#include "cylinder_scene.h"
#include "vision/feature_tracker.h"
#include "vision/head_pose.h"

namespace {

using namespace am;
constexpr int kW = 640, kH = 480;
constexpr double kF = 500;

// The 17 feature points of an average face (MediaPipe canonical mesh) in outer-eye
// distances from the eye centres, y down.
constexpr double kLayout[kFeatureCount][2] = {
    {-0.500, -0.003}, {-0.209, 0.006}, {-0.360, -0.034}, {-0.360, 0.034},  //
    {0.500, -0.003},  {0.209, 0.006},  {0.360, -0.034},  {0.360, 0.034},   //
    {-0.717, -0.241}, {-0.157, -0.267}, {0.717, -0.241}, {0.157, -0.267},  //
    {-0.276, 0.785},  {0.276, 0.785},  {0.000, 0.680},   {0.000, 0.900},   //
    {0.000, 0.349},
};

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
    std::array<Eigen::Vector2f, kFeatureCount> points() const {
        const vision::Box fb = box();
        const double eye = fb.w / 1.55, cx = fb.x + fb.w / 2.0, cy = fb.y + fb.h * 0.35;
        std::array<Eigen::Vector2f, kFeatureCount> p;
        for (int i = 0; i < kFeatureCount; ++i)
            p[static_cast<size_t>(i)] = Eigen::Vector2f(static_cast<float>(cx + kLayout[i][0] * eye),
                                                        static_cast<float>(cy + kLayout[i][1] * eye));
        return p;
    }
};

Fixture& fixture() {
    static Fixture f;
    return f;
}

void featureStep(benchmark::State& state, bool affine) {
    Fixture& f = fixture();
    vision::HeadPoseParams hp;
    hp.focalPx = kF;
    vision::HeadPoseTracker head(hp);
    vision::FeatureTrackerParams fp;
    fp.lk.affine = affine;
    vision::FeatureTracker features(fp);
    if (!head.init(f.pa, f.box()) || !features.init(f.pa, head, f.points())) {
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

void BM_FeatureStep(benchmark::State& state) { featureStep(state, false); }
void BM_FeatureStepAffine(benchmark::State& state) { featureStep(state, true); }
BENCHMARK(BM_FeatureStep)->Name("feature_step/640x480/17pts")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FeatureStepAffine)->Name("feature_step_affine/640x480/17pts")->Unit(benchmark::kMicrosecond);

}  // namespace
