// An avatar's per-frame cost: the built-in head (avatars/builtin.bin, as the firmware draws
// it by default) and a generated 10,000-vertex head (tests/common/head_glb.h at a 1.5 mm
// grid, 10,264 vertices, prepared at the first use into the build folder). The CPU
// deformation (retarget + D = W * dv), the CPU side of a DeformOn::Cpu frame (positions and
// normals), and the headless draw + glFinish with either DeformOn (Mesa llvmpipe here: report
// only, a Pi's GPU differs). Benchmark arguments: avatar 0 the built-in head, 1 the 10,000-
// vertex head; deformOn 0 Cpu, 1 VertexShader.
//
//     ./bench/bench_avatar [--benchmark_filter=Deform]
#include <GLES3/gl3.h>
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "hal/display.h"
#include "head_glb.h"
#include "render/avatar.h"
#include "render/avatar_prepare.h"

namespace am::render {
namespace {

const std::string kBuiltin = std::string(AM_SOURCE_DIR) + "/assets/avatars/builtin.bin";

template <class T>
T orDie(Result<T> r) {
    if (!r) {
        std::fprintf(stderr, "%s\n", r.error().c_str());
        std::abort();
    }
    return std::move(r.value());
}

// The generated 10,000-vertex head, prepared once per run.
const std::string& head10kPath() {
    static const std::string path = [] {
        const std::string glb = test::headGlb(1.5f).glb();
        GltfModel model = orDie(loadGltfFromMemory(
            std::span(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "head.glb"));
        const FeatureMap features = orDie(featuresFromNodes(model, "head.glb"));
        const AvatarAsset asset = orDie(prepareAvatar(model, features));
        const std::string out = std::string(AM_BINARY_DIR) + "/bench-avatar-head10k.bin";
        if (auto s = writeAvatarAsset(out, asset); !s) {
            std::fprintf(stderr, "%s\n", s.error().c_str());
            std::abort();
        }
        return out;
    }();
    return path;
}

std::unique_ptr<Avatar> loadAvatar(int64_t which = 0, DeformOn on = DeformOn::Cpu) {
    AvatarOptions options;
    options.deformOn = on;
    return orDie(Avatar::loadPrepared(which == 0 ? kBuiltin : head10kPath(), AvatarLook{},
                                      RetargetParams{}, options));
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

// D = W * dv alone (arg: avatar).
void BM_RbfWeightsTimesDv(benchmark::State& state) {
    auto avatar = loadAvatar(state.range(0));
    std::vector<Vec3f> out(avatar->faceMesh().positions.size());
    FeatureDisplacements dv = FeatureDisplacements::Random() * 3.f;
    for (auto _ : state) {
        avatar->deformer().deform(dv, out);
        benchmark::DoNotOptimize(out.data());
        dv(0, 0) += 1e-6f;
    }
    state.counters["vertices"] = static_cast<double>(out.size());
}
BENCHMARK(BM_RbfWeightsTimesDv)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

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

// The whole CPU side of a DeformOn::Cpu frame after retargeting (Avatar::deformVertices: D =
// W * dv, the normals of the deformed mesh, each file normal turned, interleaved for the
// upload); DeformOn::VertexShader has none of it (arg: avatar).
void BM_AvatarDeformVertices(benchmark::State& state) {
    auto avatar = loadAvatar(state.range(0));
    std::vector<float> vertices(avatar->faceMesh().positions.size() * 6);
    FeatureDisplacements dv = FeatureDisplacements::Random() * 3.f;
    for (auto _ : state) {
        avatar->deformVertices(dv, vertices);
        benchmark::DoNotOptimize(vertices.data());
        dv(0, 0) += 1e-6f;
    }
    state.counters["vertices"] = static_cast<double>(vertices.size() / 6);
}
BENCHMARK(BM_AvatarDeformVertices)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The share of the bound framebuffer's w x h pixels (resolved) that differ from `bg`: llvmpipe's
// time goes mostly into the fragments, so avatars of different size on screen compare by it.
double coverage(GLuint framebuffer, int w, int h, const Rgb& bg) {
    GLuint rb = 0, fbo = 0;
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    std::vector<uint8_t> rgba(size_t(w) * size_t(h) * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteRenderbuffers(1, &rb);
    const float want[3] = {bg.r * 255, bg.g * 255, bg.b * 255};
    size_t covered = 0;
    for (size_t i = 0; i < rgba.size(); i += 4)
        for (int c = 0; c < 3; ++c)
            if (std::abs(float(rgba[i + size_t(c)]) - want[c]) > 8) {
                ++covered;
                break;
            }
    return static_cast<double>(covered) / (double(w) * double(h));
}

// One headless frame: the avatar drawn at the given width and height (glFinish included).
// Args: width, height, avatar, deformOn. Report only.
void BM_AvatarHeadlessDraw(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const DeformOn on = state.range(3) == 0 ? DeformOn::Cpu : DeformOn::VertexShader;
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
    auto avatar = loadAvatar(state.range(2), on);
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
    state.counters["coverage"] = coverage((*display)->framebuffer(), w, h, AvatarLook{}.background);
    state.counters["vertices"] = static_cast<double>(avatar->faceMesh().positions.size());
    avatar->releaseGl();
    (*display)->stop();
}
BENCHMARK(BM_AvatarHeadlessDraw)
    ->ArgNames({"w", "h", "avatar", "deformOn"})
    ->Args({320, 320, 0, 0})
    ->Args({640, 480, 0, 0})
    ->Args({640, 480, 0, 1})
    ->Args({640, 480, 1, 0})
    ->Args({640, 480, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace am::render
