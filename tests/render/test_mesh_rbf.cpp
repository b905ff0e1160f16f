// CPU tests of the avatar mesh, K-means regions, RBF deformation and retargeting.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <random>

#include "render/kmeans.h"
#include "render/mesh.h"
#include "render/rbf.h"
#include "render/retarget.h"

namespace am::render {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets/avatar";

struct Fixture {
    Mesh mesh;
    FeatureMap map;
    KMeansResult regions;
    RbfDeformer rbf;
};

Fixture make(const RbfParams& params = {}) {
    Fixture fx;
    auto mesh = loadObjMesh(kAssets + "/canonical_face_model.obj");
    EXPECT_TRUE(mesh.ok()) << mesh.error();
    fx.mesh = std::move(mesh.value());
    openEyesAndMouth(fx.mesh);  // as the avatar draws it
    auto map = loadFeatureMap(kAssets + "/features.csv", fx.mesh.vertexCount());
    EXPECT_TRUE(map.ok()) << map.error();
    fx.map = map.value();
    fx.regions = avatarRegions(fx.mesh.positions, fx.map);
    auto rbf = RbfDeformer::build(fx.mesh.positions, fx.mesh.indices, fx.map, fx.regions, params);
    EXPECT_TRUE(rbf.ok()) << rbf.error();
    fx.rbf = std::move(rbf.value());
    return fx;
}

TEST(AvatarMesh, LoadsObjCountsAndAxes) {
    auto mesh = loadObjMesh(kAssets + "/canonical_face_model.obj");
    ASSERT_TRUE(mesh.ok()) << mesh.error();
    EXPECT_EQ(mesh->vertexCount(), 468);
    EXPECT_EQ(mesh->triangleCount(), 898);
    EXPECT_EQ(mesh->uvs.size(), 468u);
    // Head frame: nose tip (1) in front (smaller z) of the cheeks, forehead (10) above (smaller
    // y) the chin (152), subject's left eye corner (263) at +x. Values = 10 * OBJ cm.
    const auto& p = mesh->positions;
    EXPECT_NEAR(p[1].z(), -74.756f, 1e-3);
    EXPECT_NEAR(p[10].y(), -82.618f, 1e-3);
    EXPECT_NEAR(p[263].x(), 44.459f, 1e-3);
    EXPECT_LT(p[10].y(), p[152].y());
    // Mirror symmetry of the listed pairs.
    for (auto [r, l] :
         {std::pair{33, 263}, {133, 362}, {159, 386}, {145, 374}, {61, 291}, {70, 300}}) {
        EXPECT_NEAR(p[r].x(), -p[l].x(), 1e-4);
        EXPECT_NEAR(p[r].y(), p[l].y(), 1e-4);
        EXPECT_NEAR(p[r].z(), p[l].z(), 1e-4);
    }
    // Outward normals point toward the camera (-z) at the nose tip and forehead.
    std::vector<Vec3f> n(p.size());
    computeNormals(p, mesh->indices, n);
    EXPECT_LT(n[1].z(), -0.5f);
    EXPECT_LT(n[151].z(), -0.5f);
}

TEST(AvatarMesh, LoadErrorsNameTheFile) {
    auto missing = loadObjMesh("/nonexistent/face.obj");
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().find("/nonexistent/face.obj"), std::string::npos);
    auto map = loadFeatureMap("/nonexistent/features.csv", 468);
    ASSERT_FALSE(map.ok());
    EXPECT_NE(map.error().find("features.csv"), std::string::npos);
}

TEST(AvatarMesh, FeatureMapMatchesReadme) {
    auto map = loadFeatureMap(kAssets + "/features.csv", 468);
    ASSERT_TRUE(map.ok()) << map.error();
    EXPECT_EQ(map->vertex[static_cast<int>(Feature::REyeOuter)], 33);
    EXPECT_EQ(map->vertex[static_cast<int>(Feature::LEyeInner)], 362);
    EXPECT_EQ(map->vertex[static_cast<int>(Feature::MouthLeft)], 291);
    EXPECT_EQ(map->vertex[static_cast<int>(Feature::NoseTip)], 1);
}

TEST(AvatarMesh, OpeningEyesAndMouthLeavesHolesBoundedByTheirLoops) {
    auto mesh = loadObjMesh(kAssets + "/canonical_face_model.obj");
    ASSERT_TRUE(mesh.ok());
    EXPECT_EQ(boundaryEdges(mesh->indices).size(), 36u);  // the face oval only
    EXPECT_GT(removeTrianglesInside(*mesh, kRightEyeLoop), 0);
    EXPECT_GT(removeTrianglesInside(*mesh, kLeftEyeLoop), 0);
    EXPECT_GT(removeTrianglesInside(*mesh, kInnerLipLoop), 0);
    EXPECT_EQ(boundaryEdges(mesh->indices).size(), 36u + 16u + 16u + 20u);
}

TEST(KMeans, SeparatesClustersAndIsSeededDeterministically) {
    std::mt19937 rng(7);
    std::normal_distribution<float> noise(0.f, 1.f);
    const std::vector<Vec3f> centres = {{0, 0, 0}, {20, 0, 0}, {0, 20, 0}};
    std::vector<Vec3f> pts;
    for (int i = 0; i < 300; ++i)
        pts.push_back(centres[i % 3] + Vec3f(noise(rng), noise(rng), noise(rng)));
    const std::vector<Vec3f> seeds = {{5, 5, 0}, {15, 0, 0}, {0, 15, 0}};
    KMeansResult r = kmeans(pts, seeds);
    for (int i = 0; i < 300; ++i) EXPECT_EQ(r.labels[i], i % 3);
    for (int k = 0; k < 3; ++k) EXPECT_LT((r.centroids[k] - centres[k]).norm(), 0.3f);
    EXPECT_GT(r.iterations, 1);
}

TEST(KMeans, AvatarRegionsHoldTheirOwnFeatures) {
    Fixture fx = make();
    for (int f = 0; f < kFeatureCount; ++f)
        EXPECT_EQ(fx.regions.labels[fx.map.vertex[f]], kFeatureGroup[f]) << kFeatureNames[f];
    std::array<int, kGroupCount> counts{};
    for (int l : fx.regions.labels) ++counts[l];
    for (int g = 0; g < kGroupCount; ++g) EXPECT_GT(counts[g], 40) << "group " << g;
    // Left/right symmetric split of the eye regions (ties on the midline go to the first).
    int midline = 0;
    for (const Vec3f& p : fx.mesh.positions) midline += std::abs(p.x()) < 1e-4f;
    EXPECT_LE(std::abs(counts[0] - counts[1]), midline);
}

FeatureDisplacements randomDv(std::mt19937& rng, float scale) {
    std::uniform_real_distribution<float> u(-scale, scale);
    FeatureDisplacements dv;
    for (int f = 0; f < kFeatureCount; ++f) dv.row(f) << u(rng), u(rng), u(rng);
    return dv;
}

TEST(Rbf, ReproducesControlDisplacementsExactly) {
    Fixture fx = make();
    std::mt19937 rng(1);
    std::vector<Vec3f> out(fx.mesh.positions.size());
    float worst = 0;
    for (int trial = 0; trial < 20; ++trial) {
        const FeatureDisplacements dv = randomDv(rng, 8.f);
        fx.rbf.deform(dv, out);
        for (int f = 0; f < kFeatureCount; ++f) {
            const int v = fx.map.vertex[f];
            const Vec3f moved = out[v] - fx.mesh.positions[v];
            worst = std::max(worst, (moved - dv.row(f).transpose()).norm());
        }
    }
    RecordProperty("control_residual_mm", std::to_string(worst));
    std::printf("RBF residual at control points (8 mm dv): %.3g mm; kernel solve residual %.3g\n",
                worst, fx.rbf.rbfResidual());
    EXPECT_LT(worst, 1e-5f);
    EXPECT_LT(fx.rbf.rbfResidual(), 1e-9f);
}

TEST(Rbf, InterpolationDoesNotOvershoot) {
    Fixture fx = make();
    std::printf("RBF amplification (max row sum of |W|): %.2f\n", fx.rbf.amplification());
    EXPECT_LT(fx.rbf.amplification(), 3.f);
    // An ill-conditioned weight is refused with a message naming it.
    RbfParams bad;
    bad.sigmaWeight = 0.4f;
    bad.maxAmplification = 3.f;
    auto r = RbfDeformer::build(fx.mesh.positions, fx.mesh.indices, fx.map, fx.regions, bad);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("sigma weight 0.4"), std::string::npos) << r.error();
}

TEST(Rbf, GeodesicDistancesSeparateTheLips) {
    // With the mouth shut at rest the inner lips are 0.3 mm apart: lip_bottom moves the lower
    // one and barely the upper one (along the mesh they are far apart); with straight-line
    // distances both would move alike.
    Fixture fx = make();
    const int lipBottom = static_cast<int>(Feature::LipBottom);
    EXPECT_GT(fx.rbf.weights()(14, lipBottom), 0.6f);
    EXPECT_LT(std::abs(fx.rbf.weights()(13, lipBottom)), 0.25f);
    Fixture straight = make(RbfParams{.sigmaWeight = 0.5f, .blendMm = 12.f, .geodesic = false});
    EXPECT_NEAR(straight.rbf.weights()(13, lipBottom), straight.rbf.weights()(14, lipBottom),
                0.05f);
}

TEST(Rbf, ZeroDvGivesRestMeshExactly) {
    Fixture fx = make();
    std::vector<Vec3f> out(fx.mesh.positions.size(), Vec3f::Constant(123));
    fx.rbf.deform(FeatureDisplacements::Zero(), out);
    for (size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], fx.mesh.positions[i]) << i;
}

TEST(Rbf, FarVerticesStayPut) {
    Fixture fx = make();
    std::vector<Vec3f> d(fx.mesh.positions.size());
    float worstFar = 0;
    int farCount = 0;
    for (int f = 0; f < kFeatureCount; ++f) {
        FeatureDisplacements dv = FeatureDisplacements::Zero();
        dv.row(f) << 5, 5, 5;
        fx.rbf.displacements(dv, d);
        // Moved near the control vertex...
        EXPECT_NEAR(d[fx.map.vertex[f]].norm(), dv.row(f).norm(), 1e-4);
        // ...and not beyond 3 sigma from every control point of its region (in units of
        // each one's sigma).
        for (size_t v = 0; v < d.size(); ++v) {
            float nearest = 1e9f;
            for (int g = 0; g < kFeatureCount; ++g)
                if (kFeatureGroup[g] == kFeatureGroup[f])
                    nearest = std::min(
                        nearest,
                        (fx.mesh.positions[v] - fx.mesh.positions[fx.map.vertex[g]]).norm() /
                            fx.rbf.sigma(g));
            if (nearest > 3.f) {
                worstFar = std::max(worstFar, d[v].norm());
                ++farCount;
            }
        }
    }
    std::printf("RBF: max displacement far from the controls: %.3g mm of 8.66 mm (%d samples)\n",
                worstFar, farCount);
    EXPECT_GT(farCount, 1000);
    EXPECT_LT(worstFar, 0.05f * std::sqrt(75.f));
}

TEST(Rbf, OtherRegionsStayExactlyPut) {
    // A brow moving moves nothing of the mouth region away from its borders, and vice versa.
    Fixture fx = make();
    std::vector<Vec3f> d(fx.mesh.positions.size());
    FeatureDisplacements dv = FeatureDisplacements::Zero();
    dv.row(static_cast<int>(Feature::RBrowInner)) << 0, -8, 0;
    fx.rbf.displacements(dv, d);
    const Vec3f chin = fx.mesh.positions[152];
    EXPECT_EQ(d[152], Vec3f::Zero());
    int unmoved = 0;
    for (size_t v = 0; v < d.size(); ++v)
        if (fx.regions.labels[v] == static_cast<int>(FeatureGroup::Mouth) &&
            (fx.mesh.positions[v] - chin).norm() < 30.f) {
            EXPECT_EQ(d[v], Vec3f::Zero()) << v;
            ++unmoved;
        }
    EXPECT_GT(unmoved, 10);
}

// Largest strain |D_a - D_b| / |x_a - x_b| over the mesh edges whose ends lie in different
// regions (first) and in the same region (second).
std::pair<float, float> edgeStrains(const Fixture& fx, const FeatureDisplacements& dv) {
    std::vector<Vec3f> d(fx.mesh.positions.size());
    fx.rbf.displacements(dv, d);
    float across = 0, within = 0;
    for (auto [a, b] : uniqueEdges(fx.mesh.indices)) {
        const float strain =
            (d[a] - d[b]).norm() / (fx.mesh.positions[a] - fx.mesh.positions[b]).norm();
        if (fx.regions.labels[a] != fx.regions.labels[b])
            across = std::max(across, strain);
        else
            within = std::max(within, strain);
    }
    return {across, within};
}

TEST(Rbf, RegionBordersAreContinuous) {
    // Each feature alone, 8 mm along each axis: the border edges of the blended field stretch
    // less than the edges inside the regions do (no seam), while the hard (unblended) regions
    // tear at the border, which this bound catches.
    Fixture fx = make();
    Fixture hard = make(RbfParams{.sigmaWeight = 0.5f, .blendMm = 0.f});
    float worstAcross = 0, worstWithin = 0, hardAcross = 0, hardWithin = 0;
    for (int f = 0; f < kFeatureCount; ++f)
        for (int axis = 0; axis < 3; ++axis) {
            FeatureDisplacements dv = FeatureDisplacements::Zero();
            dv(f, axis) = 8.f;
            auto [across, within] = edgeStrains(fx, dv);
            worstAcross = std::max(worstAcross, across);
            worstWithin = std::max(worstWithin, within);
            auto [hAcross, hWithin] = edgeStrains(hard, dv);
            hardAcross = std::max(hardAcross, hAcross);
            hardWithin = std::max(hardWithin, hWithin);
        }
    std::printf(
        "RBF border strain (8 mm dv): across borders %.3f, within regions %.3f; without "
        "blending across %.3f, within %.3f\n",
        worstAcross, worstWithin, hardAcross, hardWithin);
    const float bound = 0.7f;  // mm of jump per mm of edge for 8 mm of dv
    EXPECT_LT(worstAcross, bound);
    EXPECT_LT(worstAcross, worstWithin);
    EXPECT_GT(hardAcross, bound);
}

TEST(Retarget, ScalesByEyeDistanceAndMouthWidthThenGainAndLimit) {
    Fixture fx = make();
    const float eye = eyeDistance(fx.mesh.positions, fx.map);
    const float mouth = mouthWidth(fx.mesh.positions, fx.map);
    EXPECT_NEAR(eye, 63.0f, 1.0f);  // the canonical model is life size
    EXPECT_NEAR(mouth, 49.1f, 0.5f);
    RetargetParams p;
    p.visitorEyeDistanceMm = eye / 2;  // a visitor with half the avatar's eye distance
    p.visitorMouthWidthMm = mouth * 2;
    p.gain[static_cast<int>(Feature::LBrowInner)] = 1.5f;
    p.limitMm[static_cast<int>(Feature::LipBottom)] = 4.f;
    Retargeter rt(p, eye, mouth);
    std::array<Vec3, kFeatureCount> dv{};
    for (auto& v : dv) v.setZero();
    dv[static_cast<int>(Feature::RBrowOuter)] = Vec3(0, -2, 0);
    dv[static_cast<int>(Feature::LBrowInner)] = Vec3(1, -2, 0);
    dv[static_cast<int>(Feature::MouthRight)] = Vec3(-2, 0, 0);
    dv[static_cast<int>(Feature::LipBottom)] = Vec3(0, 30, 0);
    FeatureDisplacements out;
    rt.apply(dv, out);
    EXPECT_NEAR(out(static_cast<int>(Feature::RBrowOuter), 1), -4.f, 1e-5);
    EXPECT_NEAR(out(static_cast<int>(Feature::LBrowInner), 0), 3.f, 1e-5);
    EXPECT_NEAR(out(static_cast<int>(Feature::LBrowInner), 1), -6.f, 1e-5);
    EXPECT_NEAR(out(static_cast<int>(Feature::MouthRight), 0), -1.f, 1e-5);
    EXPECT_NEAR(out.row(static_cast<int>(Feature::LipBottom)).norm(), 4.f, 1e-5);  // limited
    EXPECT_EQ(out.row(static_cast<int>(Feature::NoseTip)).norm(), 0.f);
    // Lips never pass through each other: lip_top pushed below lip_bottom is split evenly.
    dv[static_cast<int>(Feature::LipBottom)] = Vec3(0, 0, 0);
    dv[static_cast<int>(Feature::LipTop)] = Vec3(0, 3, 0);
    rt.apply(dv, out);
    EXPECT_NEAR(out(static_cast<int>(Feature::LipTop), 1),
                out(static_cast<int>(Feature::LipBottom), 1), 1e-5);
    EXPECT_NEAR(out(static_cast<int>(Feature::LipTop), 1), 0.75f, 1e-5);  // 3 mm * 0.5, halved
    // NaN from a broken tracker never reaches the mesh.
    dv[0] = Vec3(std::nan(""), 0, 0);
    rt.apply(dv, out);
    EXPECT_TRUE(out.allFinite());
}

// Triangles whose normal turned by more than 90 degrees.
int invertedTriangles(const Fixture& fx, const std::vector<uint32_t>& idx,
                      const std::vector<Vec3f>& deformed) {
    int bad = 0;
    const auto& p = fx.mesh.positions;
    for (size_t t = 0; t + 2 < idx.size(); t += 3) {
        const Vec3f n0 = (p[idx[t + 1]] - p[idx[t]]).cross(p[idx[t + 2]] - p[idx[t]]);
        const Vec3f n1 = (deformed[idx[t + 1]] - deformed[idx[t]])
                             .cross(deformed[idx[t + 2]] - deformed[idx[t]]);
        if (n0.dot(n1) <= 0) {
            if (bad == 0)
                std::printf("inverted triangle %u %u %u\n", idx[t], idx[t + 1], idx[t + 2]);
            ++bad;
        }
    }
    return bad;
}

TEST(Rbf, NoInvertedTrianglesAtTheLimits) {
    Fixture fx = make();
    const Mesh& opened = fx.mesh;
    const RetargetParams limits;
    std::vector<Vec3f> out(fx.mesh.positions.size());
    int cases = 0;
    // Each feature alone at its limit along each axis.
    for (int f = 0; f < kFeatureCount; ++f)
        for (int axis = 0; axis < 3; ++axis)
            for (float sign : {-1.f, 1.f}) {
                FeatureDisplacements dv = FeatureDisplacements::Zero();
                dv(f, axis) = sign * limits.limitMm[f];
                fx.rbf.deform(dv, out);
                EXPECT_EQ(invertedTriangles(fx, opened.indices, out), 0)
                    << kFeatureNames[f] << " axis " << axis << " sign " << sign;
                ++cases;
            }
    // The expressions at their limits, alone and together.
    auto F = [](Feature f) { return static_cast<int>(f); };
    auto atLimit = [&](FeatureDisplacements& dv, Feature f, Eigen::Vector3f dir) {
        dv.row(F(f)) = (dir.normalized() * limits.limitMm[F(f)]).transpose();
    };
    FeatureDisplacements smile = FeatureDisplacements::Zero(), open = FeatureDisplacements::Zero(),
                         brows = FeatureDisplacements::Zero(),
                         closed = FeatureDisplacements::Zero();
    atLimit(smile, Feature::MouthRight, {-1, -1, 0.3f});
    atLimit(smile, Feature::MouthLeft, {1, -1, 0.3f});
    atLimit(open, Feature::LipBottom, {0, 1, 0.2f});
    atLimit(open, Feature::LipTop, {0, -1, 0});
    for (Feature f :
         {Feature::RBrowInner, Feature::RBrowOuter, Feature::LBrowInner, Feature::LBrowOuter})
        atLimit(brows, f, {0, -1, 0});
    atLimit(closed, Feature::REyeTop, {0, 1, 0});
    atLimit(closed, Feature::LEyeTop, {0, 1, 0});
    const std::array<FeatureDisplacements, 6> expressions = {
        smile,
        open,
        brows,
        closed,
        FeatureDisplacements(smile + open + brows + closed),
        FeatureDisplacements(-smile - brows)};
    for (size_t e = 0; e < expressions.size(); ++e) {
        fx.rbf.deform(expressions[e], out);
        EXPECT_EQ(invertedTriangles(fx, opened.indices, out), 0) << "expression " << e;
        ++cases;
    }
    // Random combinations with every feature at half its limit in a random direction, with
    // lids and lips kept from crossing as the retargeter keeps them.
    const std::array<float, 2> eyeOpening = {
        fx.mesh.positions[145].y() - fx.mesh.positions[159].y(),
        fx.mesh.positions[374].y() - fx.mesh.positions[386].y()};
    std::mt19937 rng(11);
    std::normal_distribution<float> g(0.f, 1.f);
    const int trials = std::getenv("AM_RBF_TRIALS") ? std::atoi(std::getenv("AM_RBF_TRIALS")) : 200;
    for (int trial = 0; trial < trials; ++trial) {
        FeatureDisplacements dv;
        for (int f = 0; f < kFeatureCount; ++f) {
            Eigen::Vector3f d(g(rng), g(rng), g(rng));
            dv.row(f) = (d.normalized() * 0.5f * limits.limitMm[f]).transpose();
        }
        constrainOpenings(dv, eyeOpening);
        fx.rbf.deform(dv, out);
        EXPECT_EQ(invertedTriangles(fx, opened.indices, out), 0) << "trial " << trial;
        ++cases;
    }
    EXPECT_EQ(cases, 17 * 6 + 6 + trials);
}

}  // namespace
}  // namespace am::render
