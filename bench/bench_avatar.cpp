// The avatar's per-frame cost: the CPU deformation (retarget + D = W * dv over the 468-vertex
// face) and, for reference, the whole CPU side of a frame and the headless draw (Mesa
// llvmpipe here: report only, a Pi's GPU differs).
//
//     ./bench/bench_avatar [--benchmark_filter=Deform]
#include <GLES3/gl3.h>
#include <benchmark/benchmark.h>

#include <cmath>

#include "hal/display.h"
#include "render/avatar.h"

namespace am::render {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets/avatar";

std::unique_ptr<Avatar> loadAvatar() {
    auto a = Avatar::load(kAssets, AvatarLook{}, RetargetParams{});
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

// Deformation plus normals of face and back-of-head shell, as draw() does per frame.
void BM_AvatarDeformAndNormals(benchmark::State& state) {
    auto avatar = loadAvatar();
    const auto& parts = avatar->headParts();
    const size_t nFace = avatar->faceMesh().positions.size();
    std::vector<Vec3f> pos(nFace + parts.shellParent.size()), nrm(pos.size());
    std::vector<uint32_t> idx = avatar->faceMesh().indices;
    idx.insert(idx.end(), parts.shellIndices.begin(), parts.shellIndices.end());
    double t = 0;
    for (auto _ : state) {
        avatar->deform(someDv(t), std::span<Vec3f>(pos).first(nFace));
        for (size_t k = 0; k < parts.shellParent.size(); ++k) pos[nFace + k] = parts.shellRest[k];
        computeNormals(pos, idx, nrm);
        benchmark::DoNotOptimize(nrm.data());
        t += 0.01;
    }
    state.counters["vertices"] = static_cast<double>(pos.size());
}
BENCHMARK(BM_AvatarDeformAndNormals)->Unit(benchmark::kMicrosecond);

// One headless frame: the avatar drawn at the given size (glFinish included). Report only.
void BM_AvatarHeadlessDraw(benchmark::State& state) {
    const int size = static_cast<int>(state.range(0));
    hal::DisplayConfig config;
    config.width = size;
    config.height = size;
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
        avatar->draw(in, 0, 0, size, size);
        glFinish();
        t += 1.0 / 30;
    }
    avatar->releaseGl();
    (*display)->stop();
}
BENCHMARK(BM_AvatarHeadlessDraw)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace am::render
