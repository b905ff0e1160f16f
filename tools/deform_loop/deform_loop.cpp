// avatar-deform-loop: a prepared avatar's per-frame CPU deformation run N times, for counting
// its instructions under qemu-aarch64 (scripts/count-deform-instructions.sh); not installed.
//
//     avatar-deform-loop --write-head OUT.bin   the generated 10,000-vertex head (1.5 mm grid)
//     avatar-deform-loop AVATAR.bin N weights   N x D = W * dv (RbfDeformer::deform)
//     avatar-deform-loop AVATAR.bin N vertices  N x Avatar::deformVertices (+ normals)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "head_glb.h"
#include "render/avatar.h"
#include "render/avatar_prepare.h"

namespace {

using namespace am;
using namespace am::render;

int writeHead(const std::string& out) {
    const std::string glb = test::headGlb(1.5f).glb();
    auto model = loadGltfFromMemory(
        std::span(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "head.glb");
    if (!model) return std::fprintf(stderr, "%s\n", model.error().c_str()), 1;
    auto features = featuresFromNodes(*model, "head.glb");
    if (!features) return std::fprintf(stderr, "%s\n", features.error().c_str()), 1;
    auto asset = prepareAvatar(*model, *features);
    if (!asset) return std::fprintf(stderr, "%s\n", asset.error().c_str()), 1;
    if (auto s = writeAvatarAsset(out, *asset); !s)
        return std::fprintf(stderr, "%s\n", s.error().c_str()), 1;
    std::printf("%s: %d vertices\n", out.c_str(), asset->vertexCount());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc == 3 && std::string(argv[1]) == "--write-head") return writeHead(argv[2]);
    if (argc != 4 || (std::string(argv[3]) != "weights" && std::string(argv[3]) != "vertices")) {
        std::fprintf(stderr,
                     "usage: avatar-deform-loop --write-head OUT.bin\n"
                     "       avatar-deform-loop AVATAR.bin N weights|vertices\n");
        return 2;
    }
    auto avatar = Avatar::loadPrepared(argv[1], AvatarLook{}, RetargetParams{});
    if (!avatar) return std::fprintf(stderr, "%s\n", avatar.error().c_str()), 1;
    const int n = std::atoi(argv[2]);
    const bool withNormals = std::string(argv[3]) == "vertices";
    const size_t vertices = (*avatar)->faceMesh().positions.size();
    std::vector<Vec3f> positions(vertices);
    std::vector<float> interleaved(vertices * 6);
    FeatureDisplacements dv;
    for (int f = 0; f < kFeatureCount; ++f)
        dv.row(f) << std::sin(float(f)), std::cos(1.3f * float(f)),
            0.3f * std::sin(0.7f * float(f));
    dv *= 3.f;
    float sum = 0;
    for (int i = 0; i < n; ++i) {
        dv(0, 0) += 1e-3f;
        if (withNormals) {
            (*avatar)->deformVertices(dv, interleaved);
            sum += interleaved[0];
        } else {
            (*avatar)->deformer().deform(dv, positions);
            sum += positions[0].x();
        }
    }
    std::printf("%zu vertices, %d x %s, checksum %g\n", vertices, n, argv[3], double(sum));
    return 0;
}
