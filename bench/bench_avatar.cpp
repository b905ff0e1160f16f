// The built-in head's per-frame cost (avatars/builtin.bin, as the firmware draws it by
// default): the CPU deformation (retarget + D = W * dv over all its vertices) and, for
// reference, the whole CPU side of a frame and the headless draw (Mesa llvmpipe here: report
// only, a Pi's GPU differs).
//
//     ./bench/bench_avatar [--benchmark_filter=Deform]
#include <GLES3/gl3.h>
#include <benchmark/benchmark.h>

#include <cmath>

#include "hal/display.h"
#include "render/avatar.h"

namespace am::render {
namespace {

const std::string kBuiltin = std::string(AM_SOURCE_DIR) + "/assets/avatars/builtin.bin";

std::unique_ptr<Avatar> loadAvatar() {
    auto a = Avatar::loadPrepared(kBuiltin, AvatarLook{}, RetargetParams{});
    if (!a) {
        std::fprintf(stderr, "%s\n", a.error().c_str());
        std::abort();
    }
    return std::move(a.value());
}

std::array<Vec3, kFeatureCount> someDv(double t) {
    std::array<Vec3, kFeatureCount> dv;
    for (int f = 0; f < kFeatureCount; ++f)
        dv[f] = Vec3(std::sin(t + f), std::cos(1.3 * t + f), 0.3 * std::sin(0.7 * t + f)) * 3.0;
    return dv;
}

// Retarget + RBF deformation of the full face mesh (the issue's < 0.2 ms target).
void BM_AvatarDeform(benchmark::State& state) {
    auto avatar = loadAvatar();
    std::vector<Vec3f> out(avatar->faceMesh().positions.size());
    double t = 0;
    for (auto _ : state) {
        avatar->deform(someDv(t), out);
        benchmark::DoNotOptimize(out.data());
        t += 0.01;
    }
    state.counters["vertices"] = static_cast<double>(out.size());
}
BENCHMARK(BM_AvatarDeform)->Unit(benchmark::kMicrosecond);

// D = W * dv alone.
void BM_RbfWeightsTimesDv(benchmark::State& state) {
    auto avatar = loadAvatar();
    std::vector<Vec3f> out(avatar->faceMesh().positions.size());
    FeatureDisplacements dv = FeatureDisplacements::Random() * 3.f;
    for (auto _ : state) {
        avatar->deformer().deform(dv, out);
        benchmark::DoNotOptimize(out.data());
        dv(0, 0) += 1e-6f;
    }
}
BENCHMARK(BM_RbfWeightsTimesDv)->Unit(benchmark::kMicrosecond);

// Deformation plus normals of the whole mesh, as draw() does per frame.
void BM_AvatarDeformAndNormals(benchmark::State& state) {
    auto avatar = loadAvatar();
    const Mesh& mesh = avatar->faceMesh();
    std::vector<Vec3f> pos(mesh.positions.size()), nrm(pos.size());
    double t = 0;
    for (auto _ : state) {
        avatar->deform(someDv(t), pos);
        computeNormals(pos, mesh.indices, nrm);
        benchmark::DoNotOptimize(nrm.data());
        t += 0.01;
    }
    state.counters["vertices"] = static_cast<double>(pos.size());
}
BENCHMARK(BM_AvatarDeformAndNormals)->Unit(benchmark::kMicrosecond);

// One headless frame: the avatar drawn at the given width and height (glFinish included).
// Report only.
void BM_AvatarHeadlessDraw(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    hal::DisplayConfig config;
    config.width = w;
    config.height = h;
    config.snapshotEvery = 0;
    auto display =
        hal::openDisplay("headless:" + std::string(AM_BINARY_DIR) + "/bench-avatar", config);
    if (!display || !(*display)->start()) {
        state.SkipWithError("no headless EGL display");
        return;
    }
    auto avatar = loadAvatar();
    if (auto s = avatar->initGl(); !s) {
        state.SkipWithError(s.error().c_str());
        return;
    }
    AvatarInput in;
    in.visitorPresent = true;
    double t = 0;
    for (auto _ : state) {
        in.timeS = t;
        in.dv = someDv(t);
        in.head = Pose::fromEuler({20 * std::sin(t), 5 * std::cos(t), 0}, Vec3(0, 0, 600));
        glBindFramebuffer(GL_FRAMEBUFFER, (*display)->framebuffer());
        avatar->draw(in, 0, 0, w, h);
        glFinish();
        t += 1.0 / 30;
    }
    avatar->releaseGl();
    (*display)->stop();
}
BENCHMARK(BM_AvatarHeadlessDraw)
    ->Args({320, 320})
    ->Args({640, 480})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace am::render
