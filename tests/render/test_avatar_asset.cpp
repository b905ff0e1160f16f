// Preparing a glTF head as an avatar (render/avatar_prepare.h) and the prepared file
// (render/avatar_asset.h): regions, weights, round trip, and one line for each bad file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "alloc_counter.h"
#include "avatar_demo.h"
#include "builtin_head_glb.h"
#include "core/crc32.h"
#include "head_glb.h"
#include "process.h"
#include "render/avatar.h"
#include "render/avatar_asset.h"
#include "render/avatar_prepare.h"
#include "render/kmeans.h"
#include "test_data.h"

namespace am::render {
namespace {

GltfModel headModel() {
    const std::string glb = test::headGlb().glb();
    auto model = loadGltfFromMemory(
        std::span(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "head.glb");
    EXPECT_TRUE(model.ok()) << model.error();
    return model.ok() ? std::move(model.value()) : GltfModel{};
}

// The head prepared once for all tests (the RBF build is the slow part).
struct Prepared {
    GltfModel model;
    FeatureMap features;
    AvatarAsset asset;
    PrepareReport report;
};

const Prepared& prepared() {
    static const Prepared p = [] {
        Prepared out;
        out.model = headModel();
        auto f = featuresFromNodes(out.model, "head.glb");
        EXPECT_TRUE(f.ok()) << f.error();
        if (f.ok()) out.features = *f;
        auto a = prepareAvatar(out.model, out.features, {}, &out.report);
        EXPECT_TRUE(a.ok()) << a.error();
        if (a.ok()) out.asset = std::move(a.value());
        return out;
    }();
    return p;
}

TEST(AvatarPrepare, FeaturesFromNodesAreTheNearestVertices) {
    const Prepared& p = prepared();
    ASSERT_EQ(p.asset.vertexCount(), p.model.vertexCount());
    for (int f = 0; f < kFeatureCount; ++f) {
        const auto& q = test::headFeaturePointsMm()[size_t(f)];
        // The features lie on the 5 mm grid, so the nearest vertex is the point itself.
        const Vec3f expected(q[0], -q[1], -test::headZMm(q[0], q[1]));
        EXPECT_LT((p.asset.positions[size_t(p.features.vertex[size_t(f)])] - expected).norm(),
                  1e-3f)
            << kFeatureNames[size_t(f)];
    }
}

TEST(AvatarPrepare, EachFeatureIsInItsOwnGroupsRegion) {
    const Prepared& p = prepared();
    for (int f = 0; f < kFeatureCount; ++f)
        EXPECT_EQ(p.asset.regions[size_t(p.features.vertex[size_t(f)])], kFeatureGroup[size_t(f)])
            << kFeatureNames[size_t(f)];
    // Every region holds vertices beyond its controls.
    std::array<int, kGroupCount> count{};
    for (uint8_t r : p.asset.regions) ++count[r];
    for (int r = 0; r < kGroupCount; ++r) EXPECT_GT(count[size_t(r)], 50) << "region " << r;
}

TEST(AvatarPrepare, FindsTheOpeningsAndOneDrawPerMaterial) {
    const Prepared& p = prepared();
    for (int o = 0; o < 3; ++o) EXPECT_GT(p.report.openingEdges[size_t(o)], 4) << o;
    // Two face halves share the x = 0 column: welded, one column of 33 rows fewer.
    EXPECT_EQ(p.report.weldedVertices, p.asset.vertexCount() - 33);
    ASSERT_EQ(p.asset.draws.size(), 2u);
    EXPECT_EQ(p.asset.draws[0].material, 0u);
    EXPECT_EQ(p.asset.draws[1].material, 1u);
    EXPECT_EQ(p.asset.draws[1].indices.size(), 6u);
    ASSERT_EQ(p.asset.textures.size(), 1u);
    EXPECT_EQ(p.asset.textures[0].rgba, test::avatarTexturePixels());  // stored decoded
    EXPECT_EQ(p.asset.materials[0].texture, 0);
    EXPECT_FLOAT_EQ(p.asset.materials[1].baseColor[2], 0.3f);
    // The rest lids are 10 mm apart (eye top and bottom at y 25 and 15 mm).
    EXPECT_NEAR(p.asset.eyeOpeningMm[0], 10.f, 1e-3f);
    EXPECT_NEAR(p.asset.eyeOpeningMm[1], 10.f, 1e-3f);
}

TEST(AvatarPrepare, WeightsReproduceTheControlDisplacements) {
    const AvatarAsset& a = prepared().asset;
    // W's row at feature f's control vertex is the unit row e_f: D = W * dv moves it by dv_f.
    float worst = 0;
    for (int f = 0; f < kFeatureCount; ++f) {
        const int v = a.features.vertex[size_t(f)];
        for (int g = 0; g < kFeatureCount; ++g) {
            EXPECT_NEAR(a.weights(v, g), f == g ? 1.f : 0.f, 1e-4f)
                << kFeatureNames[size_t(f)] << " / " << kFeatureNames[size_t(g)];
            worst = std::max(worst, std::abs(a.weights(v, g) - (f == g ? 1.f : 0.f)));
        }
    }
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", static_cast<double>(worst));
    RecordProperty("max_control_weight_error", text);
    FeatureDisplacements dv;
    for (int f = 0; f < kFeatureCount; ++f)
        dv.row(f) << 0.5f * float(f), -1.f, 2.f - 0.1f * float(f);
    const Eigen::MatrixXf d = a.weights * dv;
    for (int f = 0; f < kFeatureCount; ++f)
        EXPECT_LT((d.row(a.features.vertex[size_t(f)]) - dv.row(f)).norm(), 1e-3f)
            << kFeatureNames[size_t(f)];
    // The eye plate is not connected to the face: it does not move.
    for (uint32_t i : a.draws[1].indices) EXPECT_EQ(d.row(i).norm(), 0.f);
    // Welded duplicates share their row of W.
    const Prepared& p = prepared();
    const int leftCount = p.model.primitives[0].vertexCount();
    const int cols = leftCount / 33;
    for (int j = 0; j < 33; ++j) {
        const int l = j * cols + cols - 1,
                  r = leftCount + j * (p.model.primitives[1].vertexCount() / 33);
        EXPECT_EQ(a.positions[size_t(l)], a.positions[size_t(r)]);
        EXPECT_EQ(a.weights.row(l), a.weights.row(r));
    }
}

TEST(AvatarPrepare, NeutralDvGivesTheRestMesh) {
    const AvatarAsset& a = prepared().asset;
    const RbfDeformer def = RbfDeformer::fromWeights(
        a.positions, a.weights, std::vector<int>(a.regions.begin(), a.regions.end()));
    std::vector<Vec3f> out(size_t(a.vertexCount()), Vec3f::Constant(7.f));
    def.deform(FeatureDisplacements::Zero(), out);
    for (int v = 0; v < a.vertexCount(); ++v)
        ASSERT_EQ(out[size_t(v)], a.positions[size_t(v)]) << v;
}

TEST(AvatarAsset, WriteThenReadIsBitExact) {
    const AvatarAsset& a = prepared().asset;
    const std::vector<uint8_t> bytes = serializeAvatarAsset(a);
    auto back = parseAvatarAsset(bytes, "mem.bin");
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_EQ(serializeAvatarAsset(*back), bytes);
    EXPECT_EQ(back->positions, a.positions);
    EXPECT_EQ(back->normals, a.normals);
    EXPECT_EQ(back->uvs, a.uvs);
    EXPECT_EQ(back->regions, a.regions);
    EXPECT_EQ(back->features.vertex, a.features.vertex);
    EXPECT_EQ(back->weights, a.weights);
    EXPECT_EQ(back->textures[0].rgba, a.textures[0].rgba);
    ASSERT_EQ(back->draws.size(), a.draws.size());
    for (size_t d = 0; d < a.draws.size(); ++d)
        EXPECT_EQ(back->draws[d].indices, a.draws[d].indices);

    const std::string dir = test::scratchDir("avatar_asset_roundtrip");
    ASSERT_TRUE(writeAvatarAsset(dir + "/a.bin", a).ok());
    auto file = loadAvatarAsset(dir + "/a.bin");
    ASSERT_TRUE(file.ok()) << file.error();
    EXPECT_EQ(serializeAvatarAsset(*file), bytes);
}

// A small valid asset: one triangle.
AvatarAsset tinyAsset() {
    AvatarAsset a;
    a.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
    a.normals.assign(3, Vec3f(0, 0, -1));
    a.uvs.assign(3, Vec2f::Zero());
    a.regions = {0, 1, 2};
    a.draws = {{0, {0, 1, 2}}};
    a.materials = {{}};
    a.weights = RbfDeformer::Weights::Zero(3, kFeatureCount);
    return a;
}

void putLe32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) b[at + size_t(i)] = static_cast<uint8_t>(v >> (8 * i));
}

// Rewrites the header's checksum after the payload was edited.
void reseal(std::vector<uint8_t>& b) {
    putLe32(b, 12, crc32(std::span(b).subspan(kAvatarAssetHeaderBytes)));
}

std::string errorOf(const std::vector<uint8_t>& bytes) {
    auto a = parseAvatarAsset(bytes, "bad.bin");
    EXPECT_FALSE(a.ok());
    if (a.ok()) return "";
    EXPECT_EQ(a.error().find('\n'), std::string::npos) << a.error();
    EXPECT_EQ(a.error().rfind("bad.bin: ", 0), 0u) << a.error();
    return a.error();
}

TEST(AvatarAsset, BadFilesGiveOneLineEach) {
    const std::vector<uint8_t> good = serializeAvatarAsset(tinyAsset());
    ASSERT_TRUE(parseAvatarAsset(good, "good.bin").ok());
    auto edit = [&](auto change) {
        std::vector<uint8_t> b = good;
        change(b);
        return b;
    };
    EXPECT_EQ(errorOf(edit([](auto& b) { b[0] = 'X'; })), "bad.bin: not a prepared avatar (magic)");
    EXPECT_EQ(errorOf(edit([](auto& b) { putLe32(b, 4, 3); })),
              "bad.bin: version 3 (this build reads 2)");
    EXPECT_EQ(errorOf({good.begin(), good.begin() + 10}),
              "bad.bin: truncated: 10 bytes, less than the 16-byte header");
    EXPECT_NE(errorOf({good.begin(), good.end() - 1}).find("truncated: the header says"),
              std::string::npos);
    EXPECT_NE(errorOf(edit([](auto& b) { b.push_back(0); })).find("1 bytes after the payload"),
              std::string::npos);
    EXPECT_EQ(errorOf(edit([](auto& b) { b[40] ^= 1; })),
              "bad.bin: checksum mismatch (damaged file)");
    // Payload offsets: 16 + (0 vertices, 4 draws, 8 materials, 12 textures, 16 features...).
    EXPECT_EQ(
        errorOf(edit([](auto& b) { putLe32(b, 16, kAvatarAssetMaxVertices + 1), reseal(b); })),
        "bad.bin: 1048577 vertices (1 .. 1048576)");
    EXPECT_EQ(errorOf(edit([](auto& b) { putLe32(b, 24, 1000), reseal(b); })),
              "bad.bin: 1000 materials (1 .. 64)");
    EXPECT_EQ(errorOf(edit([](auto& b) { putLe32(b, 28, 17), reseal(b); })),
              "bad.bin: 17 textures (at most 16)");
    EXPECT_EQ(errorOf(edit([](auto& b) { putLe32(b, 32 + 4 * 5, 3), reseal(b); })),
              "bad.bin: feature l_eye_inner is vertex 3, beyond the 3 vertices");
    // The framing follows features (68 bytes) and eye openings (8).
    const size_t framing = 32 + 68 + 8;
    EXPECT_EQ(errorOf(edit([&](auto& b) { putLe32(b, framing + 4, 0x7FC00000), reseal(b); })),
              "bad.bin: the framing is not finite");
    // One material: colour (16), texture (4), look colour (4).
    EXPECT_EQ(errorOf(edit([&](auto& b) { putLe32(b, framing + 24 + 20, 5), reseal(b); })),
              "bad.bin: material 0: look colour 5 (0 .. 4)");
    // The draw's indices follow the framing (24 bytes), the material (24), the draw's
    // material and count (8).
    const size_t firstIndex = framing + 24 + 24 + 8;
    EXPECT_EQ(errorOf(edit([&](auto& b) { putLe32(b, firstIndex + 4, 3), reseal(b); })),
              "bad.bin: draw 0: index 3 beyond the 3 vertices");
    EXPECT_EQ(errorOf(edit([&](auto& b) { putLe32(b, firstIndex - 4, 4), reseal(b); })),
              "bad.bin: draw 0: 4 indices, not triangles");
    EXPECT_EQ(errorOf(edit([&](auto& b) { putLe32(b, firstIndex - 4, 3u << 22), reseal(b); })),
              "bad.bin: more than 3145728 indices");
    // A region beyond the four groups: the first vertex's region byte.
    EXPECT_EQ(errorOf(edit([&](auto& b) { b[firstIndex + 12 + 32] = 9, reseal(b); })),
              "bad.bin: vertex 0 has region 9 of 4");
    // Every cut of the file is refused, none crashes.
    for (size_t n = 0; n < good.size(); ++n) errorOf({good.begin(), good.begin() + long(n)});
}

TEST(AvatarAsset, MissingFileIsOneLine) {
    auto a = loadAvatarAsset("/nonexistent/avatar.bin");
    ASSERT_FALSE(a.ok());
    EXPECT_EQ(a.error().rfind("/nonexistent/avatar.bin: ", 0), 0u) << a.error();
}

TEST(AvatarPrepare, FeatureJsonErrorsNameTheFileAndKey) {
    std::string all;
    for (int f = 0; f < kFeatureCount; ++f)
        all += (f ? ", \"" : "\"") + std::string(kFeatureNames[size_t(f)]) +
               "\": " + std::to_string(f);
    auto ok = parseFeatureJson("{\"points\": {" + all + "}}", "f.json", 100);
    ASSERT_TRUE(ok.ok()) << ok.error();
    EXPECT_EQ(ok->vertex[16], 16);
    auto err = [](const std::string& text) {
        auto r = parseFeatureJson(text, "f.json", 100);
        EXPECT_FALSE(r.ok()) << text;
        return r.ok() ? std::string() : r.error();
    };
    EXPECT_EQ(err("{"), "f.json: not valid JSON");
    EXPECT_EQ(err("[1]"), "f.json: expected {\"points\": {\"FEATURE\": VERTEX, ...}}");
    EXPECT_EQ(err("{\"points\": {" + all + ", \"chin\": 3}}"),
              "f.json: points.chin: not a feature point name");
    EXPECT_EQ(err("{\"points\": {\"r_eye_outer\": \"x\"}}"),
              "f.json: points.r_eye_outer: not an integer vertex index");
    EXPECT_EQ(err("{\"points\": {\"nose_tip\": 100}}"),
              "f.json: points.nose_tip: vertex 100 is not in 0 .. 99");
    EXPECT_EQ(err("{\"points\": {\"nose_tip\": -1}}"),
              "f.json: points.nose_tip: vertex -1 is not in 0 .. 99");
    EXPECT_EQ(err("{\"points\": {\"nose_tip\": 1}}"), "f.json: points.r_eye_outer: missing");
}

TEST(AvatarPrepare, MissingMarkerNodeIsOneLine) {
    GltfModel model = prepared().model;
    std::erase_if(model.nodes, [](const GltfNode& n) { return n.name == "lip_top"; });
    auto f = featuresFromNodes(model, "head.glb");
    ASSERT_FALSE(f.ok());
    EXPECT_EQ(
        f.error(),
        "head.glb: no node named lip_top (give the feature points with --features FILE.json)");
}

TEST(AvatarPrepare, ToolWritesTheAssetAndTheDebugPicture) {
    const std::string dir = test::scratchDir("prepare_avatar_tool");
    std::ofstream(dir + "/head.glb", std::ios::binary) << test::headGlb().glb();
    const auto r = test::runProcess({AM_TOOL_EXE, "prepare-avatar", dir + "/head.glb", "--out",
                                     dir + "/head.bin", "--debug-png", dir + "/head.png"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.err, "");
    auto a = loadAvatarAsset(dir + "/head.bin");
    ASSERT_TRUE(a.ok()) << a.error();
    EXPECT_EQ(serializeAvatarAsset(*a), serializeAvatarAsset(prepared().asset));
    EXPECT_GT(std::filesystem::file_size(dir + "/head.png"), 1000u);

    // The features from JSON give the same asset.
    std::string json = "{\"points\": {";
    for (int f = 0; f < kFeatureCount; ++f)
        json += (f ? ", \"" : "\"") + std::string(kFeatureNames[size_t(f)]) +
                "\": " + std::to_string(prepared().features.vertex[size_t(f)]);
    std::ofstream(dir + "/f.json") << json << "}}";
    const auto j = test::runProcess({AM_TOOL_EXE, "prepare-avatar", dir + "/head.glb", "--features",
                                     dir + "/f.json", "--out", dir + "/j.bin"});
    ASSERT_EQ(j.exitCode, 0) << j.err;
    EXPECT_EQ(test::readFile(dir + "/j.bin"), test::readFile(dir + "/head.bin"));

    std::ofstream(dir + "/bad.json") << "{\"points\": {\"nose\": 1}}";
    const auto bad = test::runProcess({AM_TOOL_EXE, "prepare-avatar", dir + "/head.glb",
                                       "--features", dir + "/bad.json", "--out", dir + "/b.bin"});
    EXPECT_EQ(bad.exitCode, 1);
    EXPECT_EQ(bad.err, "avatar-tool prepare-avatar: " + dir +
                           "/bad.json: points.nose: not a feature point name\n");

    // A head modelled in decimetres (a tenth of life size) is prepared with a warning.
    test::GlbWriter small = test::headGlb();
    nlohmann::json children = nlohmann::json::array();
    for (size_t k = 0; k < small.json["nodes"].size(); ++k) children.push_back(k);
    small.json["nodes"].push_back(
        {{"name", "root"}, {"scale", {0.1, 0.1, 0.1}}, {"children", children}});
    small.json["scenes"] = {{{"nodes", {small.json["nodes"].size() - 1}}}};
    std::ofstream(dir + "/small.glb", std::ios::binary) << small.glb();
    const auto tiny = test::runProcess(
        {AM_TOOL_EXE, "prepare-avatar", dir + "/small.glb", "--out", dir + "/small.bin"});
    EXPECT_EQ(tiny.exitCode, 0) << tiny.err;
    EXPECT_EQ(tiny.err, "avatar-tool prepare-avatar: warning: " + dir +
                            "/small.glb: the eyes are 6.0 mm apart (glTF is in metres; a "
                            "life-size head has about 63 mm)\n");
}

// A material's extras.look marks it for the [avatar.look] colour; another name is refused;
// marker nodes look_centre and pivot place the framing, else the model's box does.
TEST(AvatarPrepare, LookColoursAndFramingFromTheModel) {
    auto prepare = [](const test::GlbWriter& w) {
        const std::string glb = w.glb();
        auto model = loadGltfFromMemory(
            std::span(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "head.glb");
        EXPECT_TRUE(model.ok()) << model.error();
        auto features = featuresFromNodes(*model, "head.glb");
        EXPECT_TRUE(features.ok()) << features.error();
        return prepareAvatar(*model, *features);
    };
    const AvatarAsset& plain = prepared().asset;
    for (const AvatarAssetMaterial& m : plain.materials) EXPECT_EQ(m.look, AvatarLookColour::None);
    EXPECT_GT(plain.pivot.y(), plain.lookCentre.y()) << "the box's lowest edge (y down)";

    test::GlbWriter marked = test::headGlb();
    marked.json["materials"][0]["extras"] = {{"look", "skin"}};
    marked.json["nodes"].push_back({{"name", "look_centre"}, {"translation", {0.0, 0.01, 0.02}}});
    marked.json["nodes"].push_back({{"name", "pivot"}, {"translation", {0.0, -0.1, 0.0}}});
    for (size_t k = marked.json["nodes"].size() - 2; k < marked.json["nodes"].size(); ++k)
        marked.json["scenes"][0]["nodes"].push_back(k);
    auto a = prepare(marked);
    ASSERT_TRUE(a.ok()) << a.error();
    EXPECT_EQ(a->materials[0].look, AvatarLookColour::Skin);
    EXPECT_LT((a->lookCentre - Vec3f(0, -10, -20)).norm(), 1e-3f);
    EXPECT_LT((a->pivot - Vec3f(0, 100, 0)).norm(), 1e-3f);

    test::GlbWriter bad = test::headGlb();
    bad.json["materials"][0]["extras"] = {{"look", "nose"}};
    auto refused = prepare(bad);
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error(),
              "prepare: material skin: extras.look \"nose\" is none of skin, hair, eyes, lips");
}

TEST(AvatarPrepare, DebugPictureShowsTheRegions) {
    const AvatarAsset& a = prepared().asset;
    const RgbImage img = drawRegions(a, 128, 128);
    ASSERT_EQ(img.pixels.size(), 128u * 128u * 3u);
    // Pixels by region colour (drawRegions' palette, shading scales all channels alike):
    // every region shows, the right eye's (the subject's right) on the picture's left as
    // a camera sees it, the left eye's on its right, the mouth's below the nose's.
    const std::array<Vec3f, kGroupCount> palette = {Vec3f(220, 90, 80), Vec3f(80, 170, 230),
                                                    Vec3f(230, 190, 60), Vec3f(110, 200, 110)};
    std::array<int, kGroupCount> count{};
    std::array<Vec2f, kGroupCount> mean{};
    for (auto& m : mean) m.setZero();
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.row(y) + 3 * x;
            const Vec3f c(p[0], p[1], p[2]);
            if (c.sum() < 100) continue;  // background
            for (int r = 0; r < kGroupCount; ++r)
                if ((c.normalized() - palette[size_t(r)].normalized()).norm() < 0.05f) {
                    ++count[size_t(r)];
                    mean[size_t(r)] += Vec2f(float(x), float(y));
                }
        }
    for (int r = 0; r < kGroupCount; ++r) {
        ASSERT_GT(count[size_t(r)], 128 * 128 / 20) << "region " << r;
        mean[size_t(r)] /= float(count[size_t(r)]);
    }
    EXPECT_LT(mean[0].x(), 64.f);
    EXPECT_GT(mean[1].x(), 64.f);
    EXPECT_GT(mean[2].y(), mean[3].y());
}

// The firmware's side: the prepared file loaded into an Avatar deforms as W says.
TEST(AvatarPrepared, LoadedAvatarDeformsByItsWeights) {
    const AvatarAsset& a = prepared().asset;
    const std::string dir = test::scratchDir("avatar_prepared_load");
    ASSERT_TRUE(writeAvatarAsset(dir + "/head.bin", a).ok());
    auto avatar = Avatar::loadPrepared(dir + "/head.bin", AvatarLook{}, RetargetParams{});
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    EXPECT_EQ((*avatar)->preparedAsset().draws.size(), a.draws.size());
    EXPECT_EQ((*avatar)->faceMesh().positions, a.positions);
    EXPECT_EQ((*avatar)->features().vertex, a.features.vertex);

    FeatureDisplacements dv = FeatureDisplacements::Zero();
    dv(static_cast<int>(Feature::LipBottom), 1) = 6.f;    // mouth opens (y down)
    dv(static_cast<int>(Feature::RBrowInner), 1) = -3.f;  // right brow up
    std::vector<Vec3f> out(size_t(a.vertexCount()));
    (*avatar)->deformAvatar(dv, out);
    const Eigen::MatrixXf d = a.weights * dv;
    for (int v = 0; v < a.vertexCount(); ++v)
        ASSERT_LT((out[size_t(v)] - a.positions[size_t(v)] - d.row(v).transpose()).norm(), 1e-4f)
            << v;
    const int lip = a.features.vertex[static_cast<int>(Feature::LipBottom)];
    EXPECT_NEAR(out[size_t(lip)].y() - a.positions[size_t(lip)].y(), 6.f, 1e-3f);
    const int top = a.features.vertex[static_cast<int>(Feature::LipTop)];
    EXPECT_LT((out[size_t(top)] - a.positions[size_t(top)]).norm(), 1e-3f);
    // The eye openness of the rest mesh is 1 (its lids at the file's rest opening).
    EXPECT_NEAR(eyeOpenness(**avatar, a.positions, 0), 1.f, 1e-4f);

    // The visitor's dv goes through the retargeting: scaled by the avatar's mouth width over
    // the visitor's (50 mm wide corner to corner on this head, as on the default visitor).
    std::array<Vec3, kFeatureCount> visitor = AvatarInput::zeroDv();
    visitor[static_cast<int>(Feature::LipBottom)] = Vec3(0, 5, 0);
    (*avatar)->deform(visitor, out);
    const float scale = (*avatar)->retargeter().mouthScale();
    EXPECT_NEAR(scale, mouthWidth(a.positions, a.features) / 50.f, 1e-5f);
    EXPECT_NEAR(out[size_t(lip)].y() - a.positions[size_t(lip)].y(), 5.f * scale, 1e-3f);
}

TEST(AvatarPrepared, FrameCpuWorkAllocatesNothing) {
    const std::string dir = test::scratchDir("avatar_prepared_alloc");
    ASSERT_TRUE(writeAvatarAsset(dir + "/head.bin", prepared().asset).ok());
    auto avatar = Avatar::loadPrepared(dir + "/head.bin", AvatarLook{}, RetargetParams{});
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    std::vector<Vec3f> out((*avatar)->faceMesh().positions.size());
    AvatarInput in;
    in.visitorPresent = true;
    (*avatar)->animate(in);
    const long before = test::allocations();
    for (int i = 0; i < 50; ++i) {
        in.timeS = 0.04 * i;
        in.dv[static_cast<int>(Feature::LipBottom)] = Vec3(0, 0.2 * i, 0);
        const AvatarFrame f = (*avatar)->animate(in);
        (*avatar)->deformAvatar(f.dv, out);
        (*avatar)->deform(in.dv, out);
    }
    EXPECT_EQ(test::allocations() - before, 0);
}

TEST(AvatarPrepared, ABadFileIsOneLineNamingIt) {
    const std::string dir = test::scratchDir("avatar_prepared_bad");
    std::ofstream(dir + "/bad.bin", std::ios::binary) << "AMAV not really, no";
    auto avatar = Avatar::loadPrepared(dir + "/bad.bin", AvatarLook{}, RetargetParams{});
    ASSERT_FALSE(avatar.ok());
    EXPECT_EQ(avatar.error(),
              "avatar: " + dir + "/bad.bin: version 1953459744 (this build reads 2)");
}

// The shipped avatars (assets/avatars: the built-in head exported by `avatar-tool
// export-builtin-glb`, the others generated by tools/make_avatars.py): each .glb, prepared by
// the library as `avatar-tool prepare-avatar` does, gives the committed .bin
// (same counts, features, draws, regions; positions and weights to float rounding, as
// another compiler or CPU may round the solve differently), and the openings are there.
TEST(ShippedAvatars, PrepareToTheCommittedFiles) {
    const std::string dir = std::string(AM_SOURCE_DIR) + "/assets/avatars";
    for (const char* name : {"builtin", "mannequin", "cartoon"}) {
        SCOPED_TRACE(name);
        auto model = loadGltf(dir + "/" + name + ".glb");
        ASSERT_TRUE(model.ok()) << model.error();
        auto features = featuresFromNodes(*model, name);
        ASSERT_TRUE(features.ok()) << features.error();
        PrepareReport report;
        auto asset = prepareAvatar(*model, *features, {}, &report);
        ASSERT_TRUE(asset.ok()) << asset.error();
        for (int e = 0; e < 3; ++e) EXPECT_GT(report.openingEdges[size_t(e)], 10) << e;
        EXPECT_GT(report.eyeDistanceMm, 50.f);
        EXPECT_LT(report.eyeDistanceMm, 80.f);

        auto committed = loadAvatarAsset(dir + "/" + name + ".bin");
        ASSERT_TRUE(committed.ok()) << committed.error();
        const AvatarAsset& a = *asset;
        const AvatarAsset& b = *committed;
        ASSERT_EQ(a.vertexCount(), b.vertexCount());
        EXPECT_EQ(a.features.vertex, b.features.vertex);
        ASSERT_EQ(a.draws.size(), b.draws.size());
        for (size_t d = 0; d < a.draws.size(); ++d) {
            EXPECT_EQ(a.draws[d].material, b.draws[d].material);
            EXPECT_EQ(a.draws[d].indices, b.draws[d].indices);
        }
        ASSERT_EQ(a.materials.size(), b.materials.size());
        for (size_t m = 0; m < a.materials.size(); ++m) {
            EXPECT_TRUE(a.materials[m].baseColor.isApprox(b.materials[m].baseColor, 1e-6f));
            EXPECT_EQ(a.materials[m].look, b.materials[m].look);
        }
        EXPECT_LT((a.lookCentre - b.lookCentre).norm(), 1e-3f);
        EXPECT_LT((a.pivot - b.pivot).norm(), 1e-3f);
        EXPECT_EQ(a.textures.size(), b.textures.size());
        int regionsDiffer = 0;
        float position = 0, weight = 0;
        for (int v = 0; v < a.vertexCount(); ++v) {
            regionsDiffer += a.regions[size_t(v)] != b.regions[size_t(v)];
            position = std::max(position, (a.positions[size_t(v)] - b.positions[size_t(v)]).norm());
        }
        weight = (a.weights - b.weights).cwiseAbs().maxCoeff();
        EXPECT_EQ(regionsDiffer, 0);
        EXPECT_LT(position, 1e-3f);  // mm
        EXPECT_LT(weight, 1e-3f);
        for (int e = 0; e < 2; ++e)
            EXPECT_NEAR(a.eyeOpeningMm[size_t(e)], b.eyeOpeningMm[size_t(e)], 1e-3f);
        // Stylised means stylised: the cartoon's eyes are larger and its mouth smaller for
        // its head than the mannequin's (rest lid distance, mouth width over eye distance).
        const Vec3f mouth = a.positions[size_t(a.features.vertex[int(Feature::MouthLeft)])] -
                            a.positions[size_t(a.features.vertex[int(Feature::MouthRight)])];
        const float mouthPerEyes = mouth.norm() / report.eyeDistanceMm;
        const float eyePerEyes = a.eyeOpeningMm[0] / report.eyeDistanceMm;
        std::printf("%s: %d vertices, eyes %.1f mm apart, lids %.1f mm, mouth %.1f mm\n", name,
                    a.vertexCount(), report.eyeDistanceMm, a.eyeOpeningMm[0], mouth.norm());
        if (std::string(name) == "builtin") {
            // The MediaPipe face keeps its vertex numbers, and the framing its marker nodes.
            EXPECT_EQ(a.features.vertex[int(Feature::NoseTip)], 1);
            EXPECT_NE(a.pivot.y(), a.lookCentre.y());
        } else if (std::string(name) == "cartoon") {
            EXPECT_GT(eyePerEyes, 0.35f);
            EXPECT_LT(mouthPerEyes, 0.45f);
        } else {
            EXPECT_LT(eyePerEyes, 0.2f);
            EXPECT_GT(mouthPerEyes, 0.6f);
        }
    }
}

// The fuzz target's seed (tests/fuzz/corpus/avatar_asset) is a file of this version, so that
// the mutations start from one the reader accepts.
TEST(AvatarAsset, TheFuzzSeedIsOfThisVersion) {
    auto a =
        loadAvatarAsset(std::string(AM_SOURCE_DIR) + "/tests/fuzz/corpus/avatar_asset/tiny.bin");
    EXPECT_TRUE(a.ok()) << a.error();
}

// The committed builtin.glb is what `avatar-tool export-builtin-glb` writes from
// assets/avatar: the same bytes here; where another compiler or CPU rounds the geometry's
// trigonometry differently, the same structure with positions and normals within 1 um.
TEST(ShippedAvatars, BuiltinGlbIsTheExportOfTheBuiltinHead) {
    auto exported = tool::builtinHeadGlb(std::string(AM_SOURCE_DIR) + "/assets/avatar");
    ASSERT_TRUE(exported.ok()) << exported.error();
    const std::string path = std::string(AM_SOURCE_DIR) + "/assets/avatars/builtin.glb";
    std::ifstream in(path, std::ios::binary);
    const std::string committed((std::istreambuf_iterator<char>(in)), {});
    ASSERT_FALSE(committed.empty()) << path;
    if (*exported == committed) return;
    auto parse = [](const std::string& bytes, const char* name) {
        return loadGltfFromMemory(
            std::span(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), name);
    };
    auto a = parse(*exported, "exported.glb");
    auto b = parse(committed, "builtin.glb");
    ASSERT_TRUE(a.ok()) << a.error();
    ASSERT_TRUE(b.ok()) << b.error();
    ASSERT_EQ(a->primitives.size(), b->primitives.size());
    for (size_t p = 0; p < a->primitives.size(); ++p) {
        const GltfPrimitive& x = a->primitives[p];
        const GltfPrimitive& y = b->primitives[p];
        EXPECT_EQ(x.material, y.material) << p;
        EXPECT_EQ(x.indices, y.indices) << p;
        ASSERT_EQ(x.positions.size(), y.positions.size()) << p;
        for (size_t v = 0; v < x.positions.size(); ++v) {
            ASSERT_LT((x.positions[v] - y.positions[v]).norm(), 1e-6f) << p << " " << v;
            ASSERT_LT((x.normals[v] - y.normals[v]).norm(), 1e-4f) << p << " " << v;
        }
    }
    ASSERT_EQ(a->materials.size(), b->materials.size());
    for (size_t m = 0; m < a->materials.size(); ++m) {
        EXPECT_EQ(a->materials[m].name, b->materials[m].name);
        EXPECT_EQ(a->materials[m].look, b->materials[m].look);
        EXPECT_TRUE(a->materials[m].baseColorFactor.isApprox(b->materials[m].baseColorFactor));
    }
    ASSERT_EQ(a->nodes.size(), b->nodes.size());
    for (size_t n = 0; n < a->nodes.size(); ++n) {
        EXPECT_EQ(a->nodes[n].name, b->nodes[n].name);
        EXPECT_LT((a->nodes[n].position - b->nodes[n].position).norm(), 1e-6f);
    }
}

}  // namespace
}  // namespace am::render
