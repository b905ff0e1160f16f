// Finding an avatar's feature points by the landmark fit (render/avatar_frontal.h): the
// frontal picture and the rays back onto the mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "head_glb.h"
#include "render/avatar_frontal.h"
#include "render/avatar_prepare.h"

namespace am::render {
namespace {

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

}  // namespace
}  // namespace am::render
