// Preparing and loading an avatar (issue 20) on a generated 10,000-vertex head
// (tests/common/head_glb.h at a 1.5 mm grid): `avatar-tool prepare-avatar`'s work (glTF
// parse, features from marker nodes, regions, RBF weights), the firmware's load of the
// prepared file, and its per-frame deformation D = W * dv.
//
//     ./bench/bench_avatar_asset [--benchmark_filter=Load]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "head_glb.h"
#include "landmark_features.h"
#include "render/avatar_asset.h"
#include "render/avatar_prepare.h"
#include "vision/landmarks.h"

namespace am::render {
namespace {

const std::string& headBytes() {
    static const std::string glb = test::headGlb(1.5f).glb();
    return glb;
}

template <class T>
T orDie(Result<T> r) {
    if (!r) {
        std::fprintf(stderr, "%s\n", r.error().c_str());
        std::abort();
    }
    return std::move(r.value());
}

AvatarAsset prepareHead(PrepareReport* report = nullptr) {
    const std::string& glb = headBytes();
    GltfModel model = orDie(loadGltfFromMemory(
        std::span(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "head.glb"));
    const FeatureMap features = orDie(featuresFromNodes(model, "head.glb"));
    return orDie(prepareAvatar(model, features, {}, report));
}

void BM_PrepareAvatar(benchmark::State& state) {
    PrepareReport report;
    int vertices = 0;
    for (auto _ : state) {
        AvatarAsset a = prepareHead(&report);
        vertices = a.vertexCount();
        benchmark::DoNotOptimize(a.weights.data());
    }
    state.counters["vertices"] = vertices;
    state.counters["sigma_weight"] = report.sigmaWeight;
}
BENCHMARK(BM_PrepareAvatar)->Unit(benchmark::kMillisecond)->Iterations(3);

// From the file (page cache warm): read, checksum, parse, check.
void BM_LoadAvatarAsset(benchmark::State& state) {
    const std::string path = std::string(AM_BINARY_DIR) + "/bench_avatar_asset.bin";
    if (!writeAvatarAsset(path, prepareHead())) std::abort();
    for (auto _ : state) {
        AvatarAsset a = orDie(loadAvatarAsset(path));
        benchmark::DoNotOptimize(a.weights.data());
    }
    state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
    std::filesystem::remove(path);
}
BENCHMARK(BM_LoadAvatarAsset)->Unit(benchmark::kMillisecond);

// The shipped avatars (assets/avatars): arg 0 the mannequin, 1 the cartoon, 2 the built-in
// head. Prepare: the
// .glb read and parsed, features from its marker nodes, regions and weights (what
// `avatar-tool prepare-avatar` does); load: the committed .bin as the firmware reads it.
const char* shippedAvatar(int64_t i) {
    return i == 0 ? "mannequin" : i == 1 ? "cartoon" : "builtin";
}

void BM_PrepareShippedAvatar(benchmark::State& state) {
    const std::string path =
        std::string(AM_SOURCE_DIR) + "/assets/avatars/" + shippedAvatar(state.range(0)) + ".glb";
    int vertices = 0;
    for (auto _ : state) {
        GltfModel model = orDie(loadGltf(path));
        const FeatureMap features = orDie(featuresFromNodes(model, path));
        AvatarAsset a = orDie(prepareAvatar(model, features));
        vertices = a.vertexCount();
        benchmark::DoNotOptimize(a.weights.data());
    }
    state.counters["vertices"] = vertices;
}
BENCHMARK(BM_PrepareShippedAvatar)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// The same prepare with the feature points found by the landmark fit on the frontal picture
// (prepare-avatar on a model that names none; tools/landmark_features): arg 0 the mannequin,
// 2 the built-in head (the cartoon's large eyes are refused by that way).
void BM_PrepareShippedAvatarByLandmarks(benchmark::State& state) {
    const std::string path =
        std::string(AM_SOURCE_DIR) + "/assets/avatars/" + shippedAvatar(state.range(0)) + ".glb";
    vision::LandmarkDetector landmarks =
        orDie(vision::LandmarkDetector::load(std::string(AM_SOURCE_DIR) + "/assets/landmarks.bin"));
    int vertices = 0;
    for (auto _ : state) {
        GltfModel model = orDie(loadGltf(path));
        const AvatarAsset mesh = orDie(avatarMesh(model));
        tool::LandmarkFeatures found = tool::frontalPicture(mesh);
        if (const Status s = tool::fitLandmarks(mesh, landmarks, path, found); !s)
            return state.SkipWithError(s.error().c_str());
        AvatarAsset a = orDie(prepareAvatar(model, found.features));
        vertices = a.vertexCount();
        benchmark::DoNotOptimize(a.weights.data());
    }
    state.counters["vertices"] = vertices;
}
BENCHMARK(BM_PrepareShippedAvatarByLandmarks)
    ->Arg(0)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

void BM_LoadShippedAvatar(benchmark::State& state) {
    const std::string path =
        std::string(AM_SOURCE_DIR) + "/assets/avatars/" + shippedAvatar(state.range(0)) + ".bin";
    for (auto _ : state) {
        AvatarAsset a = orDie(loadAvatarAsset(path));
        benchmark::DoNotOptimize(a.weights.data());
    }
    state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
}
BENCHMARK(BM_LoadShippedAvatar)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// One frame's deformation, rest + W * dv over every vertex.
void BM_AvatarAssetDeform(benchmark::State& state) {
    const AvatarAsset a = prepareHead();
    const RbfDeformer d = RbfDeformer::fromWeights(
        a.positions, a.weights, std::vector<int>(a.regions.begin(), a.regions.end()));
    std::vector<Vec3f> out(a.positions.size());
    FeatureDisplacements dv = FeatureDisplacements::Random() * 3.f;
    for (auto _ : state) {
        d.deform(dv, out);
        benchmark::DoNotOptimize(out.data());
        dv(0, 0) += 1e-6f;
    }
    state.counters["vertices"] = static_cast<double>(out.size());
}
BENCHMARK(BM_AvatarAssetDeform)->Unit(benchmark::kMicrosecond);

// The CPU side of a prepared avatar's frame beyond D = W * dv: the normals of the deformed
// mesh (render::Avatar::draw recomputes them every frame).
void BM_AvatarAssetNormals(benchmark::State& state) {
    const AvatarAsset a = prepareHead();
    std::vector<uint32_t> indices;
    for (const AvatarAssetDraw& d : a.draws)
        indices.insert(indices.end(), d.indices.begin(), d.indices.end());
    std::vector<Vec3f> normals(a.positions.size());
    for (auto _ : state) {
        computeNormals(a.positions, indices, normals);
        benchmark::DoNotOptimize(normals.data());
    }
    state.counters["triangles"] = static_cast<double>(indices.size() / 3);
}
BENCHMARK(BM_AvatarAssetNormals)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace am::render
