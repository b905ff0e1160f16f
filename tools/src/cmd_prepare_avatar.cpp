// avatar-tool prepare-avatar: a glTF head to a prepared avatar (render/avatar_asset.h): the
// feature vertices from marker nodes or --features JSON, the K-means regions and the RBF
// weights W, written as one checksummed file the firmware loads without solving anything.
#include <chrono>
#include <cstdio>
#include <string>

#include "command.h"
#include "core/image_io.h"
#include "render/avatar_asset.h"
#include "render/avatar_prepare.h"
#include "render/gltf_model.h"

namespace am::tool {
namespace {

constexpr const char* kName = "avatar-tool prepare-avatar";

int runPrepareAvatar(std::span<char*> args) {
    std::string model, featuresPath, outPath, pngPath;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        if (a == "--features" || a == "--out" || a == "--debug-png") {
            if (i + 1 >= args.size()) {
                std::fprintf(stderr, "%s: %s needs a value\n", kName, a.c_str());
                return 2;
            }
            const std::string v = args[++i];
            (a == "--features" ? featuresPath : a == "--out" ? outPath : pngPath) = v;
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "%s: unknown option %s\n", kName, a.c_str());
            return 2;
        } else if (model.empty()) {
            model = a;
        } else {
            std::fprintf(stderr, "%s: one model only (%s)\n", kName, a.c_str());
            return 2;
        }
    }
    if (model.empty() || outPath.empty()) {
        std::fprintf(stderr,
                     "usage: %s MODEL.glb [--features FILE.json] --out AVATAR.bin "
                     "[--debug-png FILE.png]\n",
                     kName);
        return 2;
    }
    const auto start = std::chrono::steady_clock::now();
    auto gltf = render::loadGltf(model);
    if (!gltf) {
        std::fprintf(stderr, "%s: %s\n", kName, gltf.error().c_str());
        return 1;
    }
    auto features = featuresPath.empty()
                        ? render::featuresFromNodes(*gltf, model)
                        : render::loadFeatureJson(featuresPath, gltf->vertexCount());
    if (!features) {
        std::fprintf(stderr, "%s: %s\n", kName, features.error().c_str());
        return 1;
    }
    render::PrepareReport report;
    auto asset = render::prepareAvatar(*gltf, *features, {}, &report);
    if (!asset) {
        std::fprintf(stderr, "%s: %s: %s\n", kName, model.c_str(), asset.error().c_str());
        return 1;
    }
    if (auto s = render::writeAvatarAsset(outPath, *asset); !s) {
        std::fprintf(stderr, "%s: %s\n", kName, s.error().c_str());
        return 1;
    }
    if (!pngPath.empty()) {
        if (auto s = savePng(pngPath, render::drawRegions(*asset, 512, 512)); !s) {
            std::fprintf(stderr, "%s: %s\n", kName, s.error().c_str());
            return 1;
        }
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "%s: %d vertices (%d welded), %zu draws, %zu textures, openings "
        "(right eye, left eye, mouth) %d %d %d boundary edges, sigma weight %.1f, "
        "rbf residual %.2g, amplification %.2f, %.0f ms\n",
        outPath.c_str(), asset->vertexCount(), report.weldedVertices, asset->draws.size(),
        asset->textures.size(), report.openingEdges[0], report.openingEdges[1],
        report.openingEdges[2], static_cast<double>(report.sigmaWeight),
        static_cast<double>(report.rbfResidual), static_cast<double>(report.amplification), ms);
    // The firmware frames a life-size head (render/avatar.cpp): a model in other units or
    // a whole figure would be drawn too small or too large.
    if (!(report.eyeDistanceMm >= 30.f && report.eyeDistanceMm <= 150.f))
        std::fprintf(stderr,
                     "%s: warning: %s: the eyes are %.1f mm apart (glTF is in metres; a "
                     "life-size head has about 63 mm)\n",
                     kName, model.c_str(), static_cast<double>(report.eyeDistanceMm));
    for (int o = 0; o < 3; ++o)
        if (report.openingEdges[size_t(o)] == 0)
            std::fprintf(stderr,
                         "%s: warning: %s: the mesh is closed at the %s, which then stretches "
                         "instead of opening\n",
                         kName, model.c_str(),
                         o == 0   ? "right eye"
                         : o == 1 ? "left eye"
                                  : "mouth");
    return 0;
}

// Registered by hand: AM_TOOL_COMMAND cannot name a command with a '-'.
[[maybe_unused]] const bool registeredPrepareAvatar =
    registerCommand({"prepare-avatar", "prepare-avatar MODEL.glb [--features F.json] --out A.bin",
                     "prepare a glTF head as an avatar (regions, RBF weights)", runPrepareAvatar});

}  // namespace

}  // namespace am::tool
