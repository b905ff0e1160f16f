// avatar-tool prepare-avatar: a glTF head to a prepared avatar (render/avatar_asset.h): the
// feature vertices from marker nodes, --features JSON or, when the model names none, the
// landmark fit on a frontal picture (landmark_features.h); the K-means regions and the RBF
// weights W, written as one checksummed file the firmware loads without solving anything.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "assets.h"
#include "command.h"
#include "core/image_io.h"
#include "landmark_features.h"
#include "render/avatar_asset.h"
#include "render/avatar_prepare.h"
#include "render/gltf_model.h"

namespace am::tool {
namespace {

constexpr const char* kName = "avatar-tool prepare-avatar";

constexpr const char* kUsage =
    "usage: avatar-tool prepare-avatar MODEL.glb [--features FILE.json | --landmarks] --out "
    "AVATAR.bin\n"
    "           [--assets DIR] [--debug-png FILE.png] [--landmarks-png FILE.png]\n";

constexpr const char* kHelp =
    "Prepares a glTF 2.0 head (metres, +y up, the face toward +z) as an avatar the firmware\n"
    "loads ([avatar] model): its 17 feature points, the K-means regions and the RBF weights.\n"
    "\n"
    "The feature points (docs/avatars.md) come from, in this order:\n"
    "  --features FILE.json  {\"points\": {\"r_eye_outer\": VERTEX, ...}}, vertex indices\n"
    "  marker nodes          a node named after each feature (r_eye_outer ... nose_tip)\n"
    "  the landmark fit      when the model has no such node, or with --landmarks: the head\n"
    "                        drawn frontally, the project's 68-point landmark cascade\n"
    "                        (landmarks.bin) fitted to its face and the points cast back\n"
    "                        onto the mesh; meant for near-human faces (a stylised face's\n"
    "                        large eyes may not fit: check with --landmarks-png)\n"
    "\n"
    "Options:\n"
    "  --out AVATAR.bin        the prepared file (required)\n"
    "  --landmarks             find the points by the landmark fit even if nodes name them\n"
    "  --assets DIR            landmarks.bin's folder (else $AM_ASSET_DIR, ./assets, the\n"
    "                          installed ones)\n"
    "  --debug-png FILE.png    the regions, openings and feature points, drawn frontally\n"
    "  --landmarks-png FILE.png  the landmark fit's frontal picture with the face box, the\n"
    "                          68 points (green) and the 17 feature points (red)\n";

// A node named after any feature point: the model places its points itself.
bool namesFeatures(const render::GltfModel& model) {
    return std::any_of(model.nodes.begin(), model.nodes.end(), [](const render::GltfNode& n) {
        return featureFromName(n.name).has_value();
    });
}

// The landmark way; `png` (optional) gets the picture it fitted, or looked at in vain.
Result<LandmarkFeatures> findByLandmarks(const render::GltfModel& gltf, const std::string& model,
                                         const std::string& assets, const std::string& png) {
    auto mesh = render::avatarMesh(gltf);
    if (!mesh) return fail(model + ": " + mesh.error());
    auto landmarks = vision::LandmarkDetector::load(findAsset(assets, "landmarks.bin"));
    if (!landmarks) return Error{landmarks.error()};
    LandmarkFeatures found = frontalPicture(*mesh);
    const Status fit = fitLandmarks(*mesh, *landmarks, model, found);
    if (!png.empty())
        if (const Status s = savePng(png, drawLandmarkFit(found)); !s) return Error{s.error()};
    if (!fit) return Error{fit.error()};
    return found;
}

// "features by the landmark fit: face 285 x 204 px in a 400 x 400 picture (1.67 px/mm), 77 start
// boxes, drift 0.0107, eye contrast 0.48, 4 points off the mesh (at most 6.1 mm)".
std::string summary(const LandmarkFeatures& fit) {
    int off = 0;
    float worst = 0;
    for (const render::FrontalHit& h : fit.hits)
        if (h.offMm > 0) {
            ++off;
            worst = std::max(worst, h.offMm);
        }
    const vision::Box box = vision::shapeBox(fit.shape);
    char line[320];
    std::snprintf(line, sizeof line,
                  "features by the landmark fit: face %d x %d px in a %d x %d picture (%.2f "
                  "px/mm), %d start boxes, drift %.4f, eye contrast %.2f, %d points off the "
                  "mesh (at most %.1f mm)",
                  box.w, box.h, fit.view.width, fit.view.height,
                  static_cast<double>(fit.view.pxPerMm), fit.windows,
                  static_cast<double>(fit.drift), static_cast<double>(fit.eyeContrast), off,
                  static_cast<double>(worst));
    return line;
}

int runPrepareAvatar(std::span<char*> args) {
    std::string model, featuresPath, outPath, pngPath, assets, landmarksPng;
    bool forceLandmarks = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        if (a == "--help" || a == "-h") {
            std::printf("%s\n%s", kUsage, kHelp);
            return 0;
        }
        if (a == "--landmarks") {
            forceLandmarks = true;
        } else if (a == "--features" || a == "--out" || a == "--debug-png" || a == "--assets" ||
                   a == "--landmarks-png") {
            if (i + 1 >= args.size()) {
                std::fprintf(stderr, "%s: %s needs a value\n", kName, a.c_str());
                return 2;
            }
            const std::string v = args[++i];
            (a == "--features"    ? featuresPath
             : a == "--out"       ? outPath
             : a == "--debug-png" ? pngPath
             : a == "--assets"    ? assets
                                  : landmarksPng) = v;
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
        std::fprintf(stderr, "%s", kUsage);
        return 2;
    }
    if (forceLandmarks && !featuresPath.empty()) {
        std::fprintf(stderr, "%s: --landmarks and --features: one way of finding the points\n",
                     kName);
        return 2;
    }
    const auto start = std::chrono::steady_clock::now();
    auto gltf = render::loadGltf(model);
    if (!gltf) {
        std::fprintf(stderr, "%s: %s\n", kName, gltf.error().c_str());
        return 1;
    }
    Result<render::FeatureMap> features = Error{};
    std::string found;  // how the landmark fit found them, for the summary
    if (!featuresPath.empty()) {
        features = render::loadFeatureJson(featuresPath, gltf->vertexCount());
    } else if (!forceLandmarks && namesFeatures(*gltf)) {
        features = render::featuresFromNodes(*gltf, model);
    } else {
        auto fit = findByLandmarks(*gltf, model, assets, landmarksPng);
        if (!fit) {
            std::fprintf(stderr, "%s: %s\n", kName, fit.error().c_str());
            return 1;
        }
        found = summary(*fit);
        features = fit->features;
    }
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
    if (!found.empty()) std::printf("%s: %s\n", outPath.c_str(), found.c_str());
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
[[maybe_unused]] const bool registeredPrepareAvatar = registerCommand(
    {"prepare-avatar", "prepare-avatar MODEL.glb [--features F.json | --landmarks] --out A.bin",
     "prepare a glTF head as an avatar (feature points, regions, RBF weights)", runPrepareAvatar});

}  // namespace

}  // namespace am::tool
