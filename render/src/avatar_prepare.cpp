#include "render/avatar_prepare.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/input_file.h"
#include "raster.h"
#include "render/kmeans.h"
#include "render/retarget.h"
#include "weld.h"

namespace am::render {
namespace {

constexpr size_t kMaxFeatureJsonBytes = 64 * 1024;

// The box around an opening's feature points, widened by a quarter of its width.
struct Box {
    Vec3f lo, hi;
    bool contains(const Vec3f& p) const {
        return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
    }
};

std::array<Box, 3> openingBoxes(std::span<const Vec3f> pos, const FeatureMap& map) {
    const std::array<std::array<Feature, 4>, 3> sets = {{
        {Feature::REyeOuter, Feature::REyeInner, Feature::REyeTop, Feature::REyeBottom},
        {Feature::LEyeOuter, Feature::LEyeInner, Feature::LEyeTop, Feature::LEyeBottom},
        {Feature::MouthRight, Feature::MouthLeft, Feature::LipTop, Feature::LipBottom},
    }};
    std::array<Box, 3> boxes;
    for (size_t o = 0; o < 3; ++o) {
        Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
        for (Feature f : sets[o]) {
            const Vec3f& p = pos[size_t(map.vertex[size_t(f)])];
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
        const float margin = 0.25f * (hi.x() - lo.x()) + 0.5f;
        boxes[o] = {lo - Vec3f::Constant(margin), hi + Vec3f::Constant(margin)};
    }
    return boxes;
}

// Boundary edges of the welded mesh inside each opening's box.
std::array<std::vector<std::array<int, 2>>, 3> openingEdges(const Welded& w,
                                                            const FeatureMap& weldedMap) {
    const auto boxes = openingBoxes(w.positions, weldedMap);
    std::array<std::vector<std::array<int, 2>>, 3> out;
    for (const auto& e : boundaryEdges(w.triangles)) {
        const Vec3f mid = 0.5f * (w.positions[size_t(e[0])] + w.positions[size_t(e[1])]);
        for (size_t o = 0; o < 3; ++o)
            if (boxes[o].contains(mid)) {
                out[o].push_back(e);
                break;
            }
    }
    return out;
}

FeatureMap weldedFeatures(const FeatureMap& map, const Welded& w) {
    FeatureMap out;
    for (int f = 0; f < kFeatureCount; ++f)
        out.vertex[size_t(f)] = w.weld[size_t(map.vertex[size_t(f)])];
    return out;
}

// The K-means regions over the part of the mesh joined to the feature points by triangles:
// parts not connected to the face (hair, the back of the head, eyeballs as separate
// meshes) stay rigid (zero weights), and counted in the means they would pull the regions
// away from their features. Each of those vertices gets the region of its nearest centroid.
KMeansResult faceRegions(const Welded& w, const FeatureMap& wf, float controlWeight) {
    const int n = static_cast<int>(w.positions.size());
    const std::vector<int> part = connectedParts(w);
    std::vector<char> face(size_t(n), 0);
    for (int f : wf.vertex) face[size_t(part[size_t(f)])] = 1;
    std::vector<int> local(size_t(n), -1);
    std::vector<Vec3f> points;
    for (int v = 0; v < n; ++v)
        if (face[size_t(part[size_t(v)])]) {
            local[size_t(v)] = static_cast<int>(points.size());
            points.push_back(w.positions[size_t(v)]);
        }
    FeatureMap lf;
    for (int f = 0; f < kFeatureCount; ++f)
        lf.vertex[size_t(f)] = local[size_t(wf.vertex[size_t(f)])];
    KMeansResult sub = avatarRegions(points, lf, controlWeight);
    KMeansResult out;
    out.centroids = sub.centroids;
    out.iterations = sub.iterations;
    out.labels.resize(size_t(n));
    for (int v = 0; v < n; ++v) {
        if (local[size_t(v)] >= 0) {
            out.labels[size_t(v)] = sub.labels[size_t(local[size_t(v)])];
            continue;
        }
        int best = 0;
        float bestD = std::numeric_limits<float>::max();
        for (size_t c = 0; c < out.centroids.size(); ++c) {
            const float d = (w.positions[size_t(v)] - out.centroids[c]).squaredNorm();
            if (d < bestD) {
                bestD = d;
                best = static_cast<int>(c);
            }
        }
        out.labels[size_t(v)] = best;
    }
    return out;
}

}  // namespace

Result<FeatureMap> featuresFromNodes(const GltfModel& model, const std::string& name) {
    FeatureMap map;
    for (int f = 0; f < kFeatureCount; ++f) {
        const std::string_view feature = kFeatureNames[size_t(f)];
        const GltfNode* node = nullptr;
        for (const GltfNode& n : model.nodes)
            if (n.name == feature) {
                if (node) return fail(name + ": two nodes are named " + std::string(feature));
                node = &n;
            }
        if (!node)
            return fail(name + ": no node named " + std::string(feature) +
                        " (give the feature points with --features FILE.json)");
        float best = std::numeric_limits<float>::max();
        int index = 0, best_index = -1;
        for (const GltfPrimitive& p : model.primitives)
            for (const Eigen::Vector3f& v : p.positions) {
                const float d = (v - node->position).squaredNorm();
                if (d < best) {
                    best = d;
                    best_index = index;
                }
                ++index;
            }
        if (best_index < 0) return fail(name + ": the model has no vertices");
        map.vertex[size_t(f)] = best_index;
    }
    return map;
}

Result<FeatureMap> parseFeatureJson(std::string_view text, const std::string& name,
                                    int vertexCount) {
    const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
    if (doc.is_discarded()) return fail(name + ": not valid JSON");
    if (!doc.is_object() || !doc.contains("points") || !doc["points"].is_object())
        return fail(name + ": expected {\"points\": {\"FEATURE\": VERTEX, ...}}");
    FeatureMap map;
    std::array<bool, kFeatureCount> seen{};
    for (const auto& [key, value] : doc["points"].items()) {
        const auto feature = featureFromName(key);
        if (!feature) return fail(name + ": points." + key + ": not a feature point name");
        if (!value.is_number_integer())
            return fail(name + ": points." + key + ": not an integer vertex index");
        const int64_t v = value.get<int64_t>();
        if (v < 0 || v >= vertexCount)
            return fail(name + ": points." + key + ": vertex " + std::to_string(v) +
                        " is not in 0 .. " + std::to_string(vertexCount - 1));
        const auto f = static_cast<size_t>(*feature);
        seen[f] = true;
        map.vertex[f] = static_cast<int>(v);
    }
    for (int f = 0; f < kFeatureCount; ++f)
        if (!seen[size_t(f)])
            return fail(name + ": points." + std::string(kFeatureNames[size_t(f)]) + ": missing");
    return map;
}

Result<FeatureMap> loadFeatureJson(const std::string& path, int vertexCount) {
    auto text = readRegularFile(path, kMaxFeatureJsonBytes);
    if (!text) return Error{text.error()};
    return parseFeatureJson(*text, path, vertexCount);
}

Result<AvatarAsset> avatarMesh(const GltfModel& model) {
    AvatarAsset a;
    // Vertices of all primitives, one draw per material.
    std::vector<int> drawOfMaterial(model.materials.size(), -1);
    for (const GltfPrimitive& p : model.primitives) {
        const uint32_t base = static_cast<uint32_t>(a.positions.size());
        for (size_t v = 0; v < p.positions.size(); ++v) {
            a.positions.push_back(gltfToHeadMm(p.positions[v]));
            const Eigen::Vector3f& n = p.normals[v];
            a.normals.emplace_back(n.x(), -n.y(), -n.z());
            a.uvs.push_back(p.uvs.empty() ? Vec2f::Zero() : Vec2f(p.uvs[v]));
        }
        int& d = drawOfMaterial[size_t(p.material)];
        if (d < 0) {
            d = static_cast<int>(a.draws.size());
            a.draws.push_back({static_cast<uint32_t>(p.material), {}});
        }
        for (uint32_t i : p.indices) a.draws[size_t(d)].indices.push_back(base + i);
    }
    const int n = a.vertexCount();
    if (n == 0) return fail("prepare: the model has no vertices");
    if (static_cast<uint32_t>(n) > kAvatarAssetMaxVertices)
        return fail("prepare: " + std::to_string(n) + " vertices, more than an avatar may have (" +
                    std::to_string(kAvatarAssetMaxVertices) + ")");
    for (const GltfMaterial& m : model.materials) {
        constexpr std::array<std::string_view, kAvatarLookColours> kLooks = {"", "skin", "hair",
                                                                             "eyes", "lips"};
        const auto look = std::find(kLooks.begin(), kLooks.end(), m.look);
        if (look == kLooks.end())
            return fail("prepare: material " + m.name + ": extras.look \"" + m.look +
                        "\" is none of skin, hair, eyes, lips");
        a.materials.push_back({m.baseColorFactor, m.baseColorTexture,
                               static_cast<AvatarLookColour>(look - kLooks.begin())});
    }
    for (const GltfTexture& t : model.textures)
        a.textures.push_back(
            {static_cast<uint32_t>(t.width), static_cast<uint32_t>(t.height), t.rgba});
    if (a.textures.size() > kAvatarAssetMaxTextures)
        return fail("prepare: " + std::to_string(a.textures.size()) + " textures, more than " +
                    std::to_string(kAvatarAssetMaxTextures));
    if (a.materials.size() > kAvatarAssetMaxMaterials)
        return fail("prepare: " + std::to_string(a.materials.size()) + " materials, more than " +
                    std::to_string(kAvatarAssetMaxMaterials));
    return a;
}

Result<AvatarAsset> prepareAvatar(const GltfModel& model, const FeatureMap& features,
                                  const PrepareOptions& options, PrepareReport* report) {
    auto mesh = avatarMesh(model);
    if (!mesh) return Error{mesh.error()};
    AvatarAsset a = std::move(*mesh);
    const int n = a.vertexCount();
    for (int v : features.vertex)
        if (v < 0 || v >= n) return fail("prepare: a feature vertex is out of range");
    a.features = features;

    // Regions and weights over the welded mesh.
    const Welded w = weldVertices(a.positions, a.draws);
    const FeatureMap wf = weldedFeatures(features, w);
    for (int f = 0; f < kFeatureCount; ++f)
        for (int g = 0; g < f; ++g)
            if (wf.vertex[size_t(f)] == wf.vertex[size_t(g)])
                return fail("prepare: " + std::string(kFeatureNames[size_t(f)]) + " and " +
                            std::string(kFeatureNames[size_t(g)]) + " are the same vertex");
    // Every control vertex must fall in its own feature's region (else its neighbours do not
    // follow it): where the head around the face outweighs the controls, a centroid drifts
    // (a small face on a large head), and heavier controls hold them.
    KMeansResult regions;
    float controlWeight = options.regionControlWeight;
    for (int attempt = 0; attempt < 3; ++attempt, controlWeight *= 10.f) {
        regions = faceRegions(w, wf, controlWeight);
        bool own = true;
        for (int f = 0; f < kFeatureCount; ++f)
            own = own && regions.labels[size_t(wf.vertex[size_t(f)])] == kFeatureGroup[size_t(f)];
        if (own) break;
    }
    if (options.sigmaWeights.empty()) return fail("prepare: no sigma weight to try");
    Result<RbfDeformer> rbf = Error{};
    RbfParams params = options.rbf;
    for (float s : options.sigmaWeights) {
        params.sigmaWeight = s;
        rbf = RbfDeformer::build(w.positions, w.triangles, wf, regions, params);
        if (rbf) break;
    }
    if (!rbf) return fail("prepare: " + rbf.error());
    a.weights.resize(n, kFeatureCount);
    a.regions.resize(size_t(n));
    for (int v = 0; v < n; ++v) {
        const int wv = w.weld[size_t(v)];
        a.weights.row(v) = rbf->weights().row(wv);
        a.regions[size_t(v)] = static_cast<uint8_t>(regions.labels[size_t(wv)]);
    }
    const std::array<std::pair<Feature, Feature>, 2> lids = {
        {{Feature::REyeTop, Feature::REyeBottom}, {Feature::LEyeTop, Feature::LEyeBottom}}};
    for (size_t e = 0; e < 2; ++e)
        a.eyeOpeningMm[e] =
            std::max(0.1f, a.positions[size_t(features.vertex[size_t(lids[e].second)])].y() -
                               a.positions[size_t(features.vertex[size_t(lids[e].first)])].y());
    // Framing: the middle of the model's box, turning about the middle of its lowest edge
    // (the top of a neck, if it has one), unless marker nodes place them.
    Vec3f lo = a.positions[0], hi = lo;
    for (const Vec3f& v : a.positions) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
    }
    a.lookCentre = 0.5f * (lo + hi);
    a.pivot = Vec3f(a.lookCentre.x(), hi.y(), a.lookCentre.z());
    for (const GltfNode& node : model.nodes) {
        if (node.name == kLookCentreNode) a.lookCentre = gltfToHeadMm(node.position);
        if (node.name == kPivotNode) a.pivot = gltfToHeadMm(node.position);
    }
    if (report) {
        report->weldedVertices = static_cast<int>(w.positions.size());
        const auto edges = openingEdges(w, wf);
        for (size_t o = 0; o < 3; ++o) report->openingEdges[o] = static_cast<int>(edges[o].size());
        report->eyeDistanceMm = eyeDistance(a.positions, features);
        report->sigmaWeight = params.sigmaWeight;
        report->rbfResidual = rbf->rbfResidual();
        report->amplification = rbf->amplification();
    }
    return a;
}

RgbImage drawRegions(const AvatarAsset& a, int width, int height) {
    RgbImage img;
    img.width = width;
    img.height = height;
    img.pixels.assign(size_t(width) * size_t(height) * 3, 24);
    if (a.positions.empty() || width <= 0 || height <= 0) return img;
    // Orthographic, frontal: head x and y (y down) to pixels, the nearest surface (smallest
    // z: the face looks toward -z) kept.
    Vec3f lo = a.positions[0], hi = lo;
    for (const Vec3f& p : a.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const float span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-3f});
    const float scale = 0.9f * std::min(width, height) / span;
    const Vec2f centre(0.5f * (lo.x() + hi.x()), 0.5f * (lo.y() + hi.y()));
    auto toPixel = [&](const Vec3f& p) {
        return Vec2f(0.5f * width + scale * (p.x() - centre.x()),
                     0.5f * height + scale * (p.y() - centre.y()));
    };
    static const uint8_t palette[kGroupCount][3] = {
        {220, 90, 80}, {80, 170, 230}, {230, 190, 60}, {110, 200, 110}};
    std::vector<float> depth(size_t(width) * size_t(height), std::numeric_limits<float>::max());
    for (const AvatarAssetDraw& d : a.draws)
        for (size_t t = 0; t + 2 < d.indices.size(); t += 3) {
            const uint32_t ids[3] = {d.indices[t], d.indices[t + 1], d.indices[t + 2]};
            Vec2f q[3];
            for (int k = 0; k < 3; ++k) q[k] = toPixel(a.positions[ids[k]]);
            rasterise(q, width, height, 0.5f, [&](int x, int y, const float* b) {
                float z = 0;
                Vec3f nrm = Vec3f::Zero();
                for (int k = 0; k < 3; ++k) {
                    z += b[k] * a.positions[ids[k]].z();
                    nrm += b[k] * a.normals[ids[k]];
                }
                const size_t at = size_t(y) * size_t(width) + size_t(x);
                if (z >= depth[at]) return;
                depth[at] = z;
                // The nearest corner's region; lit from the viewer (-z).
                const int k = b[0] >= b[1] && b[0] >= b[2] ? 0 : (b[1] >= b[2] ? 1 : 2);
                const uint8_t* c = palette[a.regions[ids[k]] % kGroupCount];
                const float light = 0.35f + 0.65f * std::clamp(-nrm.normalized().z(), 0.f, 1.f);
                for (int ch = 0; ch < 3; ++ch)
                    img.pixels[3 * at + size_t(ch)] = static_cast<uint8_t>(c[ch] * light);
            });
        }
    auto plot = [&](int x, int y, const uint8_t* c) {
        if (x < 0 || y < 0 || x >= width || y >= height) return;
        std::copy_n(c, 3, &img.pixels[3 * (size_t(y) * size_t(width) + size_t(x))]);
    };
    // Opening edges (the welded mesh's boundary around the eyes and mouth) in white.
    const Welded w = weldVertices(a.positions, a.draws);
    static const uint8_t white[3] = {255, 255, 255}, yellow[3] = {255, 240, 0};
    for (const auto& edges : openingEdges(w, weldedFeatures(a.features, w)))
        for (const auto& e : edges) {
            const Vec2f p0 = toPixel(w.positions[size_t(e[0])]),
                        p1 = toPixel(w.positions[size_t(e[1])]);
            const int steps = 1 + int((p1 - p0).norm());
            for (int s = 0; s <= steps; ++s) {
                const Vec2f p = p0 + (p1 - p0) * (float(s) / float(steps));
                plot(int(p.x()), int(p.y()), white);
            }
        }
    for (int v : a.features.vertex) {
        const Vec2f p = toPixel(a.positions[size_t(v)]);
        for (int k = -4; k <= 4; ++k) {
            plot(int(p.x()) + k, int(p.y()), yellow);
            plot(int(p.x()), int(p.y()) + k, yellow);
        }
    }
    return img;
}

}  // namespace am::render
