#include "builtin_head_glb.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <span>
#include <vector>

#include "core/features.h"
#include "glb_writer.h"
#include "render/avatar_geometry.h"
#include "render/mesh.h"

namespace am::tool {
namespace {

using render::Vec3f;

// The head frame (mm, y down, z into the head) to glTF's (metres, +y up, +z toward the
// viewer): the inverse of render::gltfToHeadMm.
std::array<float, 3> toGltf(const Vec3f& p) {
    return {p.x() / 1000.f, -p.y() / 1000.f, -p.z() / 1000.f};
}

// sRGB colour to the linear base colour glTF stores (the same 2.2 power the shaders use).
std::array<float, 3> lin(float r, float g, float b, float scale = 1.f) {
    auto f = [&](float c) { return std::pow(c, 2.2f) * scale; };
    return {f(r), f(g), f(b)};
}

// The default look (render::AvatarLook) and the built-in shader's fixed colours, each
// scaled by its part's average shading there: the neck's and the mouth's occlusion, the
// hair's strand pattern, the iris's rim.
enum Material { kSkin, kLips, kBrows, kNeck, kHair, kSclera, kIris, kPupil, kMouth, kTeeth };
struct MaterialDef {
    const char* name;
    std::array<float, 3> linear;
    const char* look;  // the [avatar.look] colour that tints it (avatar_asset.h), or null
};
std::array<MaterialDef, 10> materials() {
    const std::array<float, 3> skin = lin(0.86f, 0.67f, 0.55f);
    const std::array<float, 3> hair = lin(0.23f, 0.14f, 0.08f);
    std::array<float, 3> brows{};
    for (int c = 0; c < 3; ++c) brows[size_t(c)] = 0.4f * skin[size_t(c)] + 0.6f * hair[size_t(c)];
    return {{{"skin", skin, "skin"},
             {"lips", lin(0.72f, 0.38f, 0.38f), "lips"},
             {"brows", brows, "hair"},
             {"neck", lin(0.86f, 0.67f, 0.55f, 0.92f), "skin"},
             {"hair", lin(0.23f, 0.14f, 0.08f, 0.9f), "hair"},
             {"sclera", {0.80f, 0.78f, 0.75f}, nullptr},
             {"iris", lin(0.25f, 0.42f, 0.55f, 0.75f), "eyes"},
             {"pupil", {0.01f, 0.01f, 0.01f}, nullptr},
             {"mouth", lin(0.35f, 0.08f, 0.08f, 0.55f), nullptr},
             {"teeth", lin(0.86f, 0.84f, 0.78f, 0.55f), nullptr}}};
}

// Triangles of one material over shared vertex arrays (head frame).
struct Primitive {
    Material material;
    std::vector<uint32_t> indices;  // into the source's vertices
};

struct Source {
    std::vector<Vec3f> positions, normals;
};

// The .glb writer with the head's primitives.
class Glb : public GlbWriter {
public:
    // A primitive with its own copy of the vertices its triangles use, or of all the
    // source's, in their order.
    nlohmann::json primitive(const Source& s, const Primitive& p, bool allVertices) {
        std::map<uint32_t, uint32_t> remap;
        if (allVertices)
            for (uint32_t v = 0; v < s.positions.size(); ++v) addVertex(s, v, remap);
        std::vector<uint32_t> indices;
        for (uint32_t v : p.indices) indices.push_back(addVertex(s, v, remap));
        const size_t n = remap.size();
        const int a = addAccessor(pos.data(), pos.size() * sizeof(float), 5126, "VEC3", n);
        json["accessors"][size_t(a)]["min"] = lo;
        json["accessors"][size_t(a)]["max"] = hi;
        const int b = addAccessor(nrm.data(), nrm.size() * sizeof(float), 5126, "VEC3", n);
        const int i = addAccessor(indices.data(), indices.size() * sizeof(uint32_t), 5125, "SCALAR",
                                  indices.size());
        return {{"attributes", {{"POSITION", a}, {"NORMAL", b}}},
                {"indices", i},
                {"material", static_cast<int>(p.material)}};
    }

private:
    // The primitive's vertices being gathered (glTF frame) and their box.
    std::vector<float> pos, nrm;
    std::array<float, 3> lo{}, hi{};

    uint32_t addVertex(const Source& s, uint32_t v, std::map<uint32_t, uint32_t>& remap) {
        auto [it, added] = remap.try_emplace(v, static_cast<uint32_t>(remap.size()));
        if (!added) return it->second;
        if (remap.size() == 1) {
            pos.clear();
            nrm.clear();
            lo = {1e9f, 1e9f, 1e9f};
            hi = {-1e9f, -1e9f, -1e9f};
        }
        const std::array<float, 3> g = toGltf(s.positions[v]);
        const Vec3f& n = s.normals[v];
        nrm.insert(nrm.end(), {n.x(), -n.y(), -n.z()});
        for (size_t c = 0; c < 3; ++c) {
            pos.push_back(g[c]);
            lo[c] = std::min(lo[c], g[c]);
            hi[c] = std::max(hi[c], g[c]);
        }
        return it->second;
    }
};

// A part of the head (render::Part) as a source with one primitive per material, given by
// `materialOf` for each triangle's material weights.
template <class MaterialOf>
std::pair<Source, std::vector<Primitive>> fromPart(const render::Part& part,
                                                   MaterialOf materialOf) {
    Source s;
    for (const render::PartVertex& v : part.vertices) {
        s.positions.push_back(v.pos);
        s.normals.push_back(v.normal);
    }
    std::vector<Primitive> prims;
    for (size_t t = 0; t + 2 < part.indices.size(); t += 3) {
        const Material m = materialOf(part, &part.indices[t]);
        auto it = std::find_if(prims.begin(), prims.end(),
                               [&](const Primitive& p) { return p.material == m; });
        if (it == prims.end()) {
            prims.push_back({m, {}});
            it = prims.end() - 1;
        }
        it->indices.insert(it->indices.end(), &part.indices[t], &part.indices[t + 3]);
    }
    return {s, prims};
}

// Splits the triangles `indices` of `s` along value = 0 (linear over each triangle): the
// pieces where value >= 0 to `inside`, the rest to `outside`. A triangle across the line is
// cut at new vertices on its edges (one per edge, shared by both its triangles; normals
// interpolated), appended to `s`.
void splitAt(Source& s, std::vector<float> value, std::span<const uint32_t> indices,
             std::vector<uint32_t>& inside, std::vector<uint32_t>& outside) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> cut;
    auto onEdge = [&](uint32_t a, uint32_t b) {
        const auto key = std::minmax(a, b);
        auto it = cut.find(key);
        if (it != cut.end()) return it->second;
        const float t = value[a] / (value[a] - value[b]);
        const Vec3f p = s.positions[a] + t * (s.positions[b] - s.positions[a]);
        const Vec3f n = (s.normals[a] + t * (s.normals[b] - s.normals[a])).normalized();
        s.positions.push_back(p);
        s.normals.push_back(n);
        value.push_back(0.f);
        const uint32_t id = static_cast<uint32_t>(s.positions.size() - 1);
        cut.emplace(key, id);
        return id;
    };
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        const uint32_t* tri = &indices[t];
        int in = 0;
        for (int k = 0; k < 3; ++k) in += value[tri[k]] >= 0;
        if (in == 0 || in == 3) {
            std::vector<uint32_t>& to = in == 3 ? inside : outside;
            to.insert(to.end(), tri, tri + 3);
            continue;
        }
        // Corner 0 of the rotated triangle is the odd one out (alone on its side).
        int odd = 0;
        for (int k = 0; k < 3; ++k)
            if ((value[tri[k]] >= 0) == (in == 1)) odd = k;
        const uint32_t a = tri[odd], b = tri[(odd + 1) % 3], c = tri[(odd + 2) % 3];
        const uint32_t ab = onEdge(a, b), ac = onEdge(a, c);
        std::vector<uint32_t>& alone = in == 1 ? inside : outside;
        std::vector<uint32_t>& pair = in == 1 ? outside : inside;
        alone.insert(alone.end(), {a, ab, ac});
        pair.insert(pair.end(), {ab, b, c});
        pair.insert(pair.end(), {ab, c, ac});
    }
}

// An eyeball with its pole toward the viewer, so that rings fall on the pupil's and the
// iris's edges as the built-in shader drew them (at 0.16 and 0.40 of the radius off the
// axis).
std::pair<Source, std::vector<Primitive>> eyeball(const Vec3f& c, const Vec3f& r) {
    constexpr float kPi = std::numbers::pi_v<float>;
    const float pupil = std::asin(0.16f), iris = std::asin(0.40f);
    std::vector<std::pair<float, Material>> rings = {{0.f, kPupil}};
    auto band = [&](float from, float to, int steps, Material m) {
        for (int k = 1; k <= steps; ++k)
            rings.push_back({from + (to - from) * static_cast<float>(k) / steps, m});
    };
    band(0.f, pupil, 2, kPupil);
    band(pupil, iris, 4, kIris);
    band(iris, kPi, 16, kSclera);
    constexpr int kSegments = 32;
    Source s;
    std::vector<Primitive> prims = {{kPupil, {}}, {kIris, {}}, {kSclera, {}}};
    for (const auto& ring : rings)
        for (int j = 0; j <= kSegments; ++j) {
            const float phi = 2 * kPi * static_cast<float>(j) / kSegments;
            const float st = std::sin(ring.first);
            const Vec3f u(st * std::cos(phi), st * std::sin(phi), -std::cos(ring.first));
            s.positions.push_back(c + r.cwiseProduct(u));
            s.normals.push_back(u.cwiseQuotient(r).normalized());
        }
    auto id = [&](size_t i, int j) {
        return static_cast<uint32_t>(i * (kSegments + 1) + static_cast<size_t>(j));
    };
    for (size_t i = 0; i + 1 < rings.size(); ++i) {
        Primitive& p = prims[rings[i + 1].second == kPupil  ? 0
                             : rings[i + 1].second == kIris ? 1
                                                            : 2];
        for (int j = 0; j < kSegments; ++j) {
            const std::array<std::array<uint32_t, 3>, 2> tris = {
                {{id(i, j), id(i + 1, j), id(i + 1, j + 1)},
                 {id(i, j), id(i + 1, j + 1), id(i, j + 1)}}};
            for (auto t : tris) {
                const Vec3f& a = s.positions[t[0]];
                const Vec3f& b = s.positions[t[1]];
                const Vec3f& d = s.positions[t[2]];
                const Vec3f n = (b - a).cross(d - a);
                if (n.squaredNorm() < 1e-12f) continue;  // degenerate at the pole
                if (n.dot((a + b + d) / 3.f - c) < 0) std::swap(t[1], t[2]);
                p.indices.insert(p.indices.end(), t.begin(), t.end());
            }
        }
    }
    return {s, prims};
}

}  // namespace

Result<std::string> builtinHeadGlb(const std::string& assetsDir) {
    auto mesh = render::loadObjMesh(assetsDir + "/canonical_face_model.obj");
    if (!mesh) return fail(mesh.error());
    auto features = render::loadFeatureMap(assetsDir + "/features.csv", mesh->vertexCount());
    if (!features) return fail(features.error());
    render::Mesh face = std::move(mesh.value());
    render::openEyesAndMouth(face);
    const render::HeadParts parts = render::buildHeadParts(face, *features);

    // The face and the back of the head: one surface, normals smooth across their seam;
    // the lips and brows in their own materials.
    Source head;
    head.positions = face.positions;
    head.positions.insert(head.positions.end(), parts.shellRest.begin(), parts.shellRest.end());
    std::vector<uint32_t> indices = face.indices;
    indices.insert(indices.end(), parts.shellIndices.begin(), parts.shellIndices.end());
    head.normals.assign(head.positions.size(), Vec3f::Zero());
    render::computeNormals(head.positions, indices, head.normals);
    std::vector<Material> vertexMaterial(head.positions.size(), kSkin);
    // The lips: the outer lip contour and every face vertex reached from the inner one
    // without crossing it (the rings between the two).
    for (int v : render::kOuterLipLoop) vertexMaterial[size_t(v)] = kLips;
    std::vector<int> stack(render::kInnerLipLoop.begin(), render::kInnerLipLoop.end());
    const auto edges = render::uniqueEdges(face.indices);
    std::vector<std::vector<int>> neighbours(face.positions.size());
    for (const auto& e : edges) {
        neighbours[size_t(e[0])].push_back(e[1]);
        neighbours[size_t(e[1])].push_back(e[0]);
    }
    while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        if (vertexMaterial[size_t(v)] == kLips) continue;
        vertexMaterial[size_t(v)] = kLips;
        for (int n : neighbours[size_t(v)]) stack.push_back(n);
    }
    std::vector<Primitive> headPrims = {{kSkin, {}}, {kLips, {}}, {kBrows, {}}};
    std::vector<uint32_t> rest;
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        const bool lips = vertexMaterial[indices[t]] == kLips &&
                          vertexMaterial[indices[t + 1]] == kLips &&
                          vertexMaterial[indices[t + 2]] == kLips;
        std::vector<uint32_t>& to = lips ? headPrims[kLips].indices : rest;
        to.insert(to.end(), &indices[t], &indices[t + 3]);
    }
    // The brows: where the built-in head's colour blend from their contour vertices to
    // their neighbours passed half-way.
    std::vector<float> brow(head.positions.size(), -0.5f);
    for (int v : render::kRightBrow) brow[size_t(v)] = 0.5f;
    for (int v : render::kLeftBrow) brow[size_t(v)] = 0.5f;
    splitAt(head, brow, rest, headPrims[kBrows].indices, headPrims[kSkin].indices);

    const auto skin = [](const render::Part&, const uint32_t*) { return kSkin; };
    const auto neck = [](const render::Part&, const uint32_t*) { return kNeck; };
    const auto mouth = [](const render::Part& p, const uint32_t* t) {
        for (int k = 0; k < 3; ++k)
            if (p.vertices[t[k]].material.w() < 0.5f) return kMouth;
        return kTeeth;
    };
    // The hair shell cut where the built-in shader cut it: at the hairline plane, with the
    // fringe's wave.
    const Vec3f hn = parts.hairPlane.head<3>();
    Source hair;
    std::vector<float> above;
    for (const render::PartVertex& v : parts.hair.vertices) {
        hair.positions.push_back(v.pos);
        hair.normals.push_back(v.normal);
        const Vec3f& p = v.pos;
        const float fringe = 2.5f * std::sin(p.x() * 0.09f + 0.5f) + 0.8f * std::sin(p.x() * 0.23f);
        above.push_back(hn.dot(p) - parts.hairPlane.w() - fringe);
    }
    std::vector<Primitive> hairPrims = {{kHair, {}}};
    std::vector<uint32_t> cutAway;
    splitAt(hair, above, parts.hair.indices, hairPrims[0].indices, cutAway);

    std::vector<std::pair<Source, std::vector<Primitive>>> pieces;
    pieces.push_back({head, headPrims});
    pieces.push_back(fromPart(parts.ears, skin));
    pieces.push_back(fromPart(parts.neck, neck));
    pieces.push_back({hair, hairPrims});
    for (int e = 0; e < 2; ++e)
        pieces.push_back(eyeball(parts.eyeCentre[size_t(e)], parts.eyeRadii));
    pieces.push_back(fromPart(parts.mouth, mouth));

    Glb g;
    g.json["asset"] = {{"version", "2.0"},
                       {"generator", "avatar-tool export-builtin-glb"},
                       {"copyright",
                        "face: MediaPipe canonical face model, Copyright 2020 The MediaPipe "
                        "Authors, Apache-2.0; head parts: the avatar-mirror developers"}};
    for (const MaterialDef& m : materials()) {
        nlohmann::json mat = {{"name", m.name},
                              {"pbrMetallicRoughness",
                               {{"baseColorFactor", {m.linear[0], m.linear[1], m.linear[2], 1.f}},
                                {"metallicFactor", 0.f},
                                {"roughnessFactor", 0.6f}}}};
        if (m.look) mat["extras"] = {{"look", m.look}};
        g.json["materials"].push_back(mat);
    }
    nlohmann::json prims = nlohmann::json::array();
    // The face's skin first with every face and shell vertex in order, so that the prepared
    // avatar's vertex i is the MediaPipe mesh's vertex i (i < 468).
    for (size_t k = 0; k < pieces.size(); ++k)
        for (const Primitive& p : pieces[k].second)
            if (!p.indices.empty())
                prims.push_back(g.primitive(pieces[k].first, p, k == 0 && p.material == kSkin));
    g.json["meshes"] = {{{"name", "builtin_head"}, {"primitives", prims}}};
    g.json["nodes"] = {{{"name", "builtin_head"}, {"mesh", 0}}};
    auto marker = [&](std::string_view name, const Vec3f& p) {
        g.json["nodes"].push_back({{"name", name}, {"translation", toGltf(p)}});
    };
    for (int f = 0; f < kFeatureCount; ++f)
        marker(kFeatureNames[size_t(f)], face.positions[size_t(features->vertex[size_t(f)])]);
    marker("look_centre", parts.lookCentre);
    marker("pivot", parts.pivot);
    nlohmann::json roots = nlohmann::json::array();
    for (size_t n = 0; n < g.json["nodes"].size(); ++n) roots.push_back(n);
    g.json["scenes"] = {{{"nodes", roots}}};
    g.json["scene"] = 0;
    return g.glb();
}

}  // namespace am::tool
