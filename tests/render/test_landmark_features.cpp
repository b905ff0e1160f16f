// Finding an avatar's feature points by the landmark fit (render/avatar_frontal.h,
// tools/landmark_features): the frontal picture, the rays back onto the mesh, the shipped
// avatars' points against their marker nodes, `avatar-tool prepare-avatar` on a model without
// nodes and on models with no face.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <regex>

#include "glb_fixtures.h"
#include "head_glb.h"
#include "landmark_features.h"
#include "process.h"
#include "render/avatar_asset.h"
#include "render/avatar_frontal.h"
#include "render/avatar_prepare.h"
#include "test_data.h"

namespace am::render {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets";

// One quad facing the viewer, 100 x 100 mm about the origin, with a 2 x 2 texture (red, green
// / blue, white) and base colour (1, 0.5, 1).
AvatarAsset texturedQuad() {
    AvatarAsset a;
    a.positions = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
    a.normals.assign(4, Vec3f(0, 0, -1));
    a.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    a.regions.assign(4, 0);
    a.textures.push_back(
        {2, 2, {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255}});
    a.materials.push_back({{1.f, 0.5f, 1.f, 1.f}, 0, AvatarLookColour::None});
    // Counter-clockwise seen from the viewer (-z) in the head frame (x right, y down).
    a.draws.push_back({0, {0, 2, 1, 0, 3, 2}});
    return a;
}

TEST(AvatarFrontal, DrawsBaseColourTimesTextureLitFromTheFront) {
    const AvatarAsset quad = texturedQuad();
    const FrontalView framed = frameFrontal(quad.positions, 200, 100, 0.5f);
    EXPECT_FLOAT_EQ(framed.pxPerMm, 0.5f);  // the box's 100 mm in half the picture's height
    EXPECT_EQ(framed.centreMm, Vec2f::Zero());
    // 1 px / mm with the picture's centre pixel on the origin, so that the pixels below sample
    // the texels' centres.
    const FrontalView view{201, 201, 1.f, Vec2f::Zero()};
    EXPECT_EQ(view.toHead(Vec2f(75, 75)), Vec2f(-25, -25));
    EXPECT_EQ(view.toPixel(Vec3f(-25, -25, 0)), Vec2f(75, 75));
    const RgbImage img = drawFrontal(quad, view);
    auto px = [&](int x, int y) {
        const uint8_t* p = img.row(y) + 3 * x;
        return std::array<int, 3>{p[0], p[1], p[2]};
    };
    // Lit head-on by a light 19.3 degrees above the view: 0.35 + 0.65 cos(19.3 deg) = 0.9635 of
    // the albedo, gamma 2.2: 255 * 0.9635^(1 / 2.2) = 250.7; the green texel times the base
    // colour's 0.5: 255 * 0.4818^(1 / 2.2) = 183.0; the background, 0.2 linear: 122.7.
    const std::array<int, 3> red = px(75, 75), green = px(125, 75), blue = px(75, 125),
                             white = px(125, 125), background = px(5, 5);
    std::printf("red %d %d %d, green %d %d %d, blue %d %d %d, white %d %d %d, background %d\n",
                red[0], red[1], red[2], green[0], green[1], green[2], blue[0], blue[1], blue[2],
                white[0], white[1], white[2], background[0]);
    EXPECT_EQ(red, (std::array<int, 3>{251, 0, 0}));
    EXPECT_EQ(green, (std::array<int, 3>{0, 183, 0}));
    EXPECT_EQ(blue, (std::array<int, 3>{0, 0, 251}));
    EXPECT_EQ(white, (std::array<int, 3>{251, 183, 251}));
    EXPECT_EQ(background, (std::array<int, 3>{123, 123, 123}));
}

// The tests' generated head (common/head_glb.h): a face of two halves whose shared column is
// duplicated (a UV seam) and an eye plate 10 mm behind both eye openings, not joined to it.
struct Head {
    AvatarAsset mesh;
    int faceVertices = 0;  // the face's two primitives come first
    FrontalView view;
};

const Head& head() {
    static const Head h = [] {
        Head out;
        const std::string glb = test::headGlb().glb();
        auto model = loadGltfFromMemory(
            std::span(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "head.glb");
        EXPECT_TRUE(model.ok()) << model.error();
        auto mesh = avatarMesh(*model);
        EXPECT_TRUE(mesh.ok()) << mesh.error();
        out.mesh = std::move(*mesh);
        out.faceVertices = model->primitives[0].vertexCount() + model->primitives[1].vertexCount();
        out.view = frameFrontal(out.mesh.positions, 400, 400);
        return out;
    }();
    return h;
}

TEST(AvatarFrontal, RaysLandOnTheFaceAtTheNearestVertex) {
    const Head& h = head();
    // Face vertices' own pixels, a point between grid vertices, one in the middle of the right
    // eye's opening (the ray passes through the face and meets the eye plate) and one beyond
    // the face's outline.
    std::vector<Vec2f> points;
    std::vector<int> expected;
    for (int v : {40, 200, 333, 517}) {
        points.push_back(h.view.toPixel(h.mesh.positions[size_t(v)]));
        expected.push_back(v);
    }
    const Vec3f& a = h.mesh.positions[200];
    points.push_back(h.view.toPixel(a + Vec3f(1.f, 1.f, 0)));  // 1.4 mm off a 5 mm grid vertex
    points.push_back(h.view.toPixel(Vec3f(-30, -20, 0)));      // the right eye's centre
    points.push_back(Vec2f(2.f, 2.f));                         // the picture's corner
    auto hits = castFrontal(h.mesh, h.view, points);
    ASSERT_TRUE(hits.ok()) << hits.error();
    ASSERT_EQ(hits->size(), points.size());
    auto samePlace = [&](int v, int w) {
        return (h.mesh.positions[size_t(v)] - h.mesh.positions[size_t(w)]).norm() < 1e-4f;
    };
    for (size_t k = 0; k < expected.size(); ++k) {
        const FrontalHit& hit = (*hits)[k];
        EXPECT_TRUE(samePlace(hit.vertex, expected[k])) << k;
        EXPECT_EQ(hit.offMm, 0.f) << k;
        EXPECT_LT((hit.point - h.mesh.positions[size_t(expected[k])]).norm(), 0.05f) << k;
    }
    const FrontalHit& between = (*hits)[4];
    EXPECT_TRUE(samePlace(between.vertex, 200));
    EXPECT_EQ(between.offMm, 0.f);
    // Through the opening: the face's vertex nearest to the ray, on the opening's rim (the
    // ellipse is 15 x 5 mm on a 5 mm grid), not the eye plate's.
    for (size_t k : {size_t(5), size_t(6)}) {
        const FrontalHit& hit = (*hits)[k];
        SCOPED_TRACE(k);
        EXPECT_LT(hit.vertex, h.faceVertices);
        const Vec2f ray = h.view.toHead(points[k]);
        EXPECT_NEAR(hit.offMm, (h.mesh.positions[size_t(hit.vertex)].head<2>() - ray).norm(),
                    1e-3f);
        float nearest = std::numeric_limits<float>::max();
        for (const AvatarAssetDraw& d : h.mesh.draws)
            for (uint32_t v : d.indices)
                if (int(v) < h.faceVertices)
                    nearest = std::min(nearest, (h.mesh.positions[v].head<2>() - ray).norm());
        EXPECT_NEAR(hit.offMm, nearest, 1e-3f);
    }
    std::printf(
        "through the eye opening: %.2f mm to the rim's vertex; beyond the outline: "
        "%.1f mm\n",
        static_cast<double>((*hits)[5].offMm), static_cast<double>((*hits)[6].offMm));
    EXPECT_GT((*hits)[5].offMm, 3.f);
    EXPECT_LT((*hits)[5].offMm, 6.f);

    // No point on the mesh at all.
    const std::vector<Vec2f> outside = {Vec2f(1, 1), Vec2f(398, 398)};
    auto none = castFrontal(h.mesh, h.view, outside);
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.error(), "no fitted point's ray meets the mesh");
}

// The shipped avatars' feature points found by the landmark fit, against their marker nodes'
// control vertices: distance in mm and as a share of the distance between the outer eye
// corners (the inter-ocular distance of the landmark benchmarks).
struct Found {
    Status status;
    tool::LandmarkFeatures fit;
    std::array<float, kFeatureCount> errorMm{};
    float eyeCornersMm = 0;
};

Found findOnShipped(const std::string& name) {
    Found out;
    auto model = loadGltf(kAssets + "/avatars/" + name + ".glb");
    EXPECT_TRUE(model.ok()) << model.error();
    auto known = featuresFromNodes(*model, name);
    EXPECT_TRUE(known.ok()) << known.error();
    auto mesh = avatarMesh(*model);
    EXPECT_TRUE(mesh.ok()) << mesh.error();
    auto landmarks = vision::LandmarkDetector::load(kAssets + "/landmarks.bin");
    EXPECT_TRUE(landmarks.ok()) << landmarks.error();
    if (!model || !known || !mesh || !landmarks) return out;
    out.fit = tool::frontalPicture(*mesh);
    out.status = tool::fitLandmarks(*mesh, *landmarks, name, out.fit);
    auto at = [&](int v) { return mesh->positions[size_t(v)]; };
    out.eyeCornersMm =
        (at(known->vertex[int(Feature::REyeOuter)]) - at(known->vertex[int(Feature::LEyeOuter)]))
            .norm();
    std::printf("%s: %s; start boxes %d, drift %.4f, eye contrast %.2f\n", name.c_str(),
                out.status ? "fitted" : out.status.error().c_str(), out.fit.windows,
                static_cast<double>(out.fit.drift), static_cast<double>(out.fit.eyeContrast));
    if (out.fit.hits.size() != size_t(kFeatureCount)) return out;
    for (int f = 0; f < kFeatureCount; ++f) {
        const int v = out.fit.hits[size_t(f)].vertex;
        out.errorMm[size_t(f)] = (at(v) - at(known->vertex[size_t(f)])).norm();
        std::printf("  %-13.*s %5.1f mm %5.1f %% (x %+5.1f, y %+5.1f mm)%s\n",
                    int(kFeatureNames[size_t(f)].size()), kFeatureNames[size_t(f)].data(),
                    static_cast<double>(out.errorMm[size_t(f)]),
                    static_cast<double>(100.f * out.errorMm[size_t(f)] / out.eyeCornersMm),
                    static_cast<double>(at(v).x() - at(known->vertex[size_t(f)]).x()),
                    static_cast<double>(at(v).y() - at(known->vertex[size_t(f)]).y()),
                    out.fit.hits[size_t(f)].offMm > 0 ? " (the ray passes by the face)" : "");
    }
    float sum = 0, worst = 0;
    for (float e : out.errorMm) {
        sum += e;
        worst = std::max(worst, e);
    }
    std::printf(
        "  mean %.1f mm (%.1f %%), worst %.1f mm (%.1f %%) of %.1f mm between the outer "
        "eye corners\n",
        static_cast<double>(sum / kFeatureCount),
        static_cast<double>(100.f * sum / kFeatureCount / out.eyeCornersMm),
        static_cast<double>(worst), static_cast<double>(100.f * worst / out.eyeCornersMm),
        static_cast<double>(out.eyeCornersMm));
    return out;
}

float mean(const std::array<float, kFeatureCount>& e) {
    float s = 0;
    for (float v : e) s += v;
    return s / kFeatureCount;
}

// Measured: the built-in head 8.4 mm mean (9.4 % of its 88.9 mm between the outer eye corners),
// worst 15.0 mm (a brow's outer end); the mannequin 9.0 mm (9.5 % of 95.0 mm), worst 23.6 mm
// (a brow's outer end again: its brows are shorter than a person's). The eyes of both come out
// high (the built-in head's by 5-12 mm: the cascade takes the lower edge of its dark brow band
// for the lids). Held to 12 % and 30 %, a vertex or two of slack on the mannequin's 2.5 mm grid.
TEST(LandmarkFeatures, NearHumanAvatarsLandNearTheirMarkerNodes) {
    for (const char* name : {"builtin", "mannequin"}) {
        SCOPED_TRACE(name);
        const Found f = findOnShipped(name);
        ASSERT_TRUE(f.status.ok()) << f.status.error();
        const float worst = *std::max_element(f.errorMm.begin(), f.errorMm.end());
        EXPECT_LT(mean(f.errorMm), 0.12f * f.eyeCornersMm);
        EXPECT_LT(worst, 0.30f * f.eyeCornersMm);
    }
}

// The cartoon's 35 x 30 mm eye openings: the cascade fits a person's eyes inside them, both lid
// points of the right eye take one vertex of the upper rim (the lower one 30 mm off its node),
// and the tool refuses; its marker nodes stay the way to prepare it.
TEST(LandmarkFeatures, TheCartoonsLargeEyesDefeatTheCascade) {
    const Found f = findOnShipped("cartoon");
    ASSERT_FALSE(f.status.ok());
    EXPECT_EQ(f.status.error(),
              "cartoon: the landmark fit puts r_eye_top and r_eye_bottom on one vertex; give the "
              "feature points as marker nodes or with --features FILE.json");
    EXPECT_GT(f.errorMm[int(Feature::REyeBottom)], 0.2f * f.eyeCornersMm);
}

// A .glb's JSON and BIN chunks, to edit and write again.
test::GlbWriter readGlb(const std::string& bytes) {
    auto u32 = [&](size_t at) {
        uint32_t v = 0;
        std::memcpy(&v, bytes.data() + at, 4);
        return size_t{v};
    };
    test::GlbWriter w;
    const size_t jsonBytes = u32(12);
    w.json = nlohmann::json::parse(bytes.substr(20, jsonBytes));
    w.json.erase("buffers");
    const size_t bin = 20 + jsonBytes;
    if (bin + 8 <= bytes.size()) w.bin = bytes.substr(bin + 8, u32(bin));
    return w;
}

// The milliseconds of the tool's summary line ("..., 436 ms").
double reportedMs(const std::string& out) {
    std::smatch m;
    return std::regex_search(out, m, std::regex(R"(, (\d+) ms\n)")) ? std::stod(m[1]) : -1;
}

// `avatar-tool prepare-avatar` on the mannequin with its feature nodes renamed: no node names a
// feature, so the tool fits the landmarks, and gives what --landmarks gives on the original.
TEST(LandmarkFeatures, ToolFindsThePointsOfAModelWithoutMarkerNodes) {
    const std::string dir = test::scratchDir("landmark_features_tool");
    const std::string original = kAssets + "/avatars/mannequin.glb";
    test::GlbWriter w = readGlb(test::readFile(original));
    int renamed = 0;
    for (auto& node : w.json["nodes"])
        if (node.contains("name") && featureFromName(node["name"].get<std::string>())) {
            node["name"] = "marker_" + node["name"].get<std::string>();
            ++renamed;
        }
    EXPECT_EQ(renamed, kFeatureCount);
    std::ofstream(dir + "/unnamed.glb", std::ios::binary) << w.glb();

    const auto r =
        test::runProcess({AM_TOOL_EXE, "prepare-avatar", dir + "/unnamed.glb", "--assets", kAssets,
                          "--out", dir + "/unnamed.bin", "--landmarks-png", dir + "/unnamed.png"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.err, "");
    std::printf("%s", r.out.c_str());
    EXPECT_NE(r.out.find("features by the landmark fit: "), std::string::npos) << r.out;
    // Its time is bench_avatar_asset's (BM_PrepareShippedAvatarByLandmarks); the line says it.
    EXPECT_GT(reportedMs(r.out), 0) << r.out;
    EXPECT_GT(std::filesystem::file_size(dir + "/unnamed.png"), 10000u);

    const auto forced = test::runProcess({AM_TOOL_EXE, "prepare-avatar", original, "--landmarks",
                                          "--assets", kAssets, "--out", dir + "/forced.bin"});
    ASSERT_EQ(forced.exitCode, 0) << forced.err;
    EXPECT_EQ(test::readFile(dir + "/forced.bin"), test::readFile(dir + "/unnamed.bin"));
    const auto nodes =
        test::runProcess({AM_TOOL_EXE, "prepare-avatar", original, "--out", dir + "/nodes.bin"});
    ASSERT_EQ(nodes.exitCode, 0) << nodes.err;
    EXPECT_EQ(nodes.out.find("features by the landmark fit"), std::string::npos) << nodes.out;
    auto a = loadAvatarAsset(dir + "/unnamed.bin");
    auto b = loadAvatarAsset(dir + "/nodes.bin");
    ASSERT_TRUE(a.ok()) << a.error();
    ASSERT_TRUE(b.ok()) << b.error();
    EXPECT_NE(a->features.vertex, b->features.vertex);
    EXPECT_EQ(a->vertexCount(), b->vertexCount());
}

// A ball of radius 90 mm (48 x 24 quads) and a 200 mm cube, skin-coloured, without nodes.
test::GlbWriter ballGlb() {
    std::vector<float> pos, nrm;
    std::vector<uint32_t> idx;
    const int nu = 48, nv = 24;
    for (int j = 0; j <= nv; ++j)
        for (int i = 0; i <= nu; ++i) {
            const double th = std::numbers::pi * j / nv, ph = 2 * std::numbers::pi * i / nu;
            const float x = float(std::sin(th) * std::sin(ph)), y = float(std::cos(th)),
                        z = float(std::sin(th) * std::cos(ph));
            pos.insert(pos.end(), {0.09f * x, 0.09f * y, 0.09f * z});
            nrm.insert(nrm.end(), {x, y, z});
        }
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const uint32_t a = uint32_t(j * (nu + 1) + i), b = a + 1, c = a + nu + 2,
                           d = a + nu + 1;
            idx.insert(idx.end(), {a, d, c, a, c, b});
        }
    test::GlbWriter w;
    const int p = w.addAccessor(pos, 5126, "VEC3", pos.size() / 3);
    const int n = w.addAccessor(nrm, 5126, "VEC3", nrm.size() / 3);
    const int i = w.addAccessor(idx, 5125, "SCALAR", idx.size());
    w.json["materials"] = {
        {{"name", "skin"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.6, 0.3, 0.2, 1}}}}}};
    w.json["meshes"] = {
        {{"primitives",
          {{{"attributes", {{"POSITION", p}, {"NORMAL", n}}}, {"indices", i}, {"material", 0}}}}}};
    w.json["nodes"] = {{{"name", "ball"}, {"mesh", 0}}};
    w.json["scenes"] = {{{"nodes", {0}}}};
    w.json["scene"] = 0;
    return w;
}

test::GlbWriter cubeGlb() {
    std::vector<float> pos, nrm;
    std::vector<uint32_t> idx;
    for (int axis = 0; axis < 3; ++axis)
        for (int sign : {-1, 1}) {
            const uint32_t base = uint32_t(pos.size() / 3);
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            for (auto [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
                float p[3], q[3] = {0, 0, 0};
                p[axis] = 0.1f * float(sign);
                p[u] = 0.1f * float(a);
                p[v] = 0.1f * float(b * sign);
                q[axis] = float(sign);
                pos.insert(pos.end(), p, p + 3);
                nrm.insert(nrm.end(), q, q + 3);
            }
            idx.insert(idx.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        }
    test::GlbWriter w = ballGlb();
    w.json.erase("accessors");
    w.json.erase("bufferViews");
    w.bin.clear();
    const int p = w.addAccessor(pos, 5126, "VEC3", pos.size() / 3);
    const int n = w.addAccessor(nrm, 5126, "VEC3", nrm.size() / 3);
    const int i = w.addAccessor(idx, 5125, "SCALAR", idx.size());
    w.json["meshes"] = {
        {{"primitives",
          {{{"attributes", {{"POSITION", p}, {"NORMAL", n}}}, {"indices", i}, {"material", 0}}}}}};
    return w;
}

TEST(LandmarkFeatures, AModelWithNoFaceIsOneLine) {
    const std::string dir = test::scratchDir("landmark_features_no_face");
    for (const auto& [name, glb] : {std::pair{"ball", ballGlb()}, {"cube", cubeGlb()}}) {
        SCOPED_TRACE(name);
        const std::string path = dir + "/" + name + ".glb";
        std::ofstream(path, std::ios::binary) << glb.glb();
        const auto r = test::runProcess({AM_TOOL_EXE, "prepare-avatar", path, "--assets", kAssets,
                                         "--out", dir + "/" + name + ".bin"});
        std::printf("%s", r.err.c_str());
        EXPECT_EQ(r.exitCode, 1);
        EXPECT_EQ(r.out, "");
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_EQ(r.err.rfind("avatar-tool prepare-avatar: " + path +
                                  ": no face found in the frontal picture (",
                              0),
                  0u)
            << r.err;
        EXPECT_NE(r.err.find("); give the feature points as marker nodes or with --features "
                             "FILE.json\n"),
                  std::string::npos)
            << r.err;
        EXPECT_FALSE(std::filesystem::exists(dir + "/" + name + ".bin"));
    }
    // Without the cascade's model: one line naming the file.
    const auto r = test::runProcess({AM_TOOL_EXE, "prepare-avatar", dir + "/ball.glb", "--assets",
                                     dir + "/none", "--out", dir + "/ball.bin"});
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(r.err.rfind("avatar-tool prepare-avatar: " + dir + "/none/landmarks.bin: ", 0), 0u)
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(LandmarkFeatures, HelpSaysHowThePointsAreFound) {
    const auto r = test::runProcess({AM_TOOL_EXE, "prepare-avatar", "--help"});
    EXPECT_EQ(r.exitCode, 0);
    EXPECT_EQ(r.out.rfind("usage: avatar-tool prepare-avatar MODEL.glb", 0), 0u) << r.out;
    for (const char* option : {"--features", "--landmarks", "--landmarks-png", "--assets",
                               "--debug-png", "the landmark fit"})
        EXPECT_NE(r.out.find(option), std::string::npos) << option;
    const auto both = test::runProcess({AM_TOOL_EXE, "prepare-avatar", "m.glb", "--landmarks",
                                        "--features", "f.json", "--out", "a.bin"});
    EXPECT_EQ(both.exitCode, 2);
    EXPECT_EQ(both.err,
              "avatar-tool prepare-avatar: --landmarks and --features: one way of finding the "
              "points\n");
}

}  // namespace
}  // namespace am::render
