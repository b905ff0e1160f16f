// CPU tests of the avatar (no GL): loading the built-in head, the mirror convention, the
// generated head parts, idle motion, presence fades and the demo script.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "alloc_counter.h"
#include "avatar_demo.h"
#include "render/avatar.h"
#include "render/avatar_geometry.h"

namespace am::render {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets/avatar";
const std::string kBuiltin = std::string(AM_SOURCE_DIR) + "/assets/avatars/builtin.bin";

std::unique_ptr<Avatar> load(const RetargetParams& rp = {}, const AvatarOptions& options = {}) {
    auto a = Avatar::loadPrepared(kBuiltin, AvatarLook{}, rp, options);
    EXPECT_TRUE(a.ok()) << a.error();
    return a.ok() ? std::move(a.value()) : nullptr;
}

// Normalised device x of a head-frame point after the frame's head transform.
float ndcX(const Avatar& avatar, const AvatarFrame& frame, const Vec3f& p) {
    const AvatarMatrices m = avatar.matrices(frame, 1.f);
    const Eigen::Vector4f clip =
        m.projection * m.headModelView * Eigen::Vector4f(p.x(), p.y(), p.z(), 1);
    return clip.x() / clip.w();
}

TEST(Avatar, LoadErrorNamesTheFile) {
    auto a =
        Avatar::loadPrepared("/nonexistent/avatars/builtin.bin", AvatarLook{}, RetargetParams{});
    ASSERT_FALSE(a.ok());
    EXPECT_NE(a.error().find("/nonexistent/avatars/builtin.bin"), std::string::npos) << a.error();
}

TEST(Avatar, MirrorConvention) {
    auto avatar = load();
    ASSERT_TRUE(avatar);
    const Vec3f nose =
        avatar->faceMesh().positions[avatar->features().vertex[static_cast<int>(Feature::NoseTip)]];
    const Vec3f rightBrow =
        avatar->faceMesh()
            .positions[avatar->features().vertex[static_cast<int>(Feature::RBrowOuter)]];
    AvatarFrame frontal;
    // Mirrored: the visitor's right brow (head x < 0) shows on the screen's right...
    EXPECT_GT(ndcX(*avatar, frontal, rightBrow), 0.1f);
    // ...and turning to their right (yaw > 0) turns the avatar's nose toward the screen's right.
    AvatarFrame turned;
    turned.R = Pose::fromEuler({30, 0, 0}, Vec3::Zero()).R;
    EXPECT_NEAR(ndcX(*avatar, frontal, nose), 0.f, 1e-3f);
    EXPECT_GT(ndcX(*avatar, turned, nose), 0.1f);
    // Unmirrored (as the camera sees the visitor) both go to the screen's left.
    RetargetParams camera;
    camera.mirror = false;
    avatar->setRetarget(camera);
    EXPECT_LT(ndcX(*avatar, frontal, rightBrow), -0.1f);
    EXPECT_LT(ndcX(*avatar, turned, nose), -0.1f);
    EXPECT_FALSE(avatar->matrices(frontal, 1.f).mirrored);
}

TEST(Avatar, HeadShellMeetsTheFaceEdgeAndFacesOutward) {
    auto mesh = loadObjMesh(kAssets + "/canonical_face_model.obj");
    ASSERT_TRUE(mesh.ok()) << mesh.error();
    auto features = loadFeatureMap(kAssets + "/features.csv", mesh->vertexCount());
    ASSERT_TRUE(features.ok()) << features.error();
    openEyesAndMouth(*mesh);
    const HeadParts h = buildHeadParts(*mesh, *features);
    const auto& face = mesh->positions;
    std::vector<Vec3f> pos(face.begin(), face.end());
    pos.insert(pos.end(), h.shellRest.begin(), h.shellRest.end());
    // Every outer-edge vertex of the face is a corner of the shell (no gap).
    int edgeCorners = 0;
    for (uint32_t i : h.shellIndices) edgeCorners += i < face.size();
    EXPECT_GT(edgeCorners, 36);
    int outward = 0, total = 0;
    for (size_t t = 0; t + 2 < h.shellIndices.size(); t += 3) {
        const Vec3f& a = pos[h.shellIndices[t]];
        const Vec3f& b = pos[h.shellIndices[t + 1]];
        const Vec3f& c = pos[h.shellIndices[t + 2]];
        const Vec3f n = (b - a).cross(c - a);
        if (n.squaredNorm() < 1e-8f) continue;
        outward += n.dot((a + b + c) / 3.f - h.skullCentre) > 0;
        ++total;
    }
    EXPECT_GT(total, 500);
    EXPECT_GE(outward, total * 98 / 100);
    // The back of the head is a head's depth behind the nose tip.
    float back = -1e9f;
    for (const Vec3f& p : h.shellRest) back = std::max(back, p.z());
    EXPECT_GT(back - face[1].z(), 170.f);
    EXPECT_LT(back - face[1].z(), 230.f);
}

TEST(Avatar, EyeOpennessFollowsTheLids) {
    auto avatar = load();
    ASSERT_TRUE(avatar);
    std::vector<Vec3f> out(avatar->faceMesh().positions.size());
    auto dv = AvatarInput::zeroDv();
    avatar->deform(dv, out);
    EXPECT_NEAR(eyeOpenness(*avatar, out, 0), 1.f, 1e-4f);
    dv[static_cast<int>(Feature::REyeTop)] = Vec3(0, 7, 0);  // down by more than the opening
    avatar->deform(dv, out);
    EXPECT_LT(eyeOpenness(*avatar, out, 0), 0.15f);
    EXPECT_NEAR(eyeOpenness(*avatar, out, 1), 1.f, 1e-4f);
}

// The painted lid follows the visitor's closure, not the avatar's mesh: a visitor's shut eye
// (its upper lid down by RetargetParams::visitorEyeOpeningMm, the lower up a little) is a
// shut eye on every shipped avatar, though the mannequin's and the cartoon's lids travel 6 of
// their 10 and 30 mm; an open or raised lid is an open one, half-way half-way; each eye its
// own; and the idle blink shuts them too.
TEST(Avatar, EyeClosureIsTheVisitorsOnEveryAvatar) {
    for (const char* name : {"builtin", "mannequin", "cartoon"}) {
        AvatarOptions options;
        options.motion.blinkIntervalS = 4;
        auto a =
            Avatar::loadPrepared(std::string(AM_SOURCE_DIR) + "/assets/avatars/" + name + ".bin",
                                 AvatarLook{}, {}, options);
        ASSERT_TRUE(a.ok()) << a.error();
        const Retargeter& rt = (*a)->retargeter();
        const float opening = (*a)->preparedAsset().eyeOpeningMm[0];
        std::printf("%-9s rest opening %4.1f mm, a shut eye's lids come together by %.1f mm\n",
                    name, opening, rt.closedEyeTravel(0));
        EXPECT_LE(rt.closedEyeTravel(0), opening + 1e-4f) << name;
        const auto closure = [&](float top, float bottom, int eye) {
            auto dv = AvatarInput::zeroDv();
            dv[static_cast<int>(Feature::REyeTop)] = Vec3(0, top, 0);
            dv[static_cast<int>(Feature::REyeBottom)] = Vec3(0, bottom, 0);
            FeatureDisplacements out;
            rt.apply(dv, out);
            return rt.eyeClosure(out, eye);
        };
        EXPECT_EQ(closure(7, -0.5f, 0), 1.f) << name;
        EXPECT_EQ(closure(7, 0, 0), 1.f) << name;
        EXPECT_EQ(closure(7, -0.5f, 1), 0.f) << name;  // the left eye stays open
        EXPECT_EQ(closure(0, 0, 0), 0.f) << name;
        EXPECT_EQ(closure(-1.5f, 0, 0), 0.f) << name;  // a raised lid
        EXPECT_GT(closure(3, 0, 0), 0.4f) << name;
        EXPECT_LT(closure(3, 0, 0), 0.8f) << name;
        float blink = 0;
        AvatarInput idle;
        for (double t = 0; t < 12; t += 0.01) {
            idle.timeS = t;
            blink = std::max(blink, rt.eyeClosure((*a)->animate(idle).dv, 0));
        }
        EXPECT_GT(blink, 0.999f) << name;  // (sampled every 10 ms)
    }
}

// The lid is painted over the eyeballs' materials, found at load: the built-in head's sclera,
// iris and pupil (tools/builtin: materials 5, 6, 7) and nothing else; on the other shipped
// avatars some material, never the skin the lids are made of.
TEST(Avatar, FindsTheEyeballMaterials) {
    auto avatar = load();
    ASSERT_TRUE(avatar);
    const size_t materials = avatar->preparedAsset().materials.size();
    ASSERT_EQ(materials, 10u);
    for (uint32_t m = 0; m < materials; ++m)
        EXPECT_EQ(avatar->isEyeball(m), m >= 5 && m <= 7) << "material " << m;
    for (const char* name : {"mannequin", "cartoon"}) {
        auto a = Avatar::loadPrepared(
            std::string(AM_SOURCE_DIR) + "/assets/avatars/" + name + ".bin", AvatarLook{}, {});
        ASSERT_TRUE(a.ok()) << a.error();
        const AvatarAsset& p = (*a)->preparedAsset();
        int eyeballs = 0;
        for (uint32_t m = 0; m < p.materials.size(); ++m) eyeballs += (*a)->isEyeball(m);
        EXPECT_GE(eyeballs, 1) << name;
        const uint32_t top = uint32_t((*a)->features().vertex[static_cast<int>(Feature::REyeTop)]);
        for (const AvatarAssetDraw& d : p.draws) {
            if (std::find(d.indices.begin(), d.indices.end(), top) != d.indices.end()) {
                EXPECT_FALSE((*a)->isEyeball(d.material)) << name << ": the lid's material";
            }
        }
    }
}

TEST(Avatar, IdleBreathesAndBlinks) {
    AvatarOptions options;
    options.motion.blinkIntervalS = 4;
    auto avatar = load({}, options);
    ASSERT_TRUE(avatar);
    AvatarInput idle;
    std::vector<Vec3f> out(avatar->faceMesh().positions.size());
    float minOpen = 1, maxAngle = 0;
    for (double t = 0; t < 12; t += 0.02) {
        idle.timeS = t;
        const AvatarFrame f = avatar->animate(idle);
        avatar->deformAvatar(f.dv, out);
        minOpen = std::min(minOpen, eyeOpenness(*avatar, out, 0));
        maxAngle = std::max(maxAngle, static_cast<float>(Eigen::AngleAxisd(f.R).angle()));
    }
    EXPECT_LT(minOpen, 0.3f);                    // blinked
    EXPECT_GT(maxAngle, 2.0f * 3.14159f / 180);  // swayed
}

TEST(Avatar, PresenceFadesBetweenIdleAndTracking) {
    AvatarOptions options;
    options.motion.presenceFadeS = 0.4f;
    auto avatar = load({}, options);
    ASSERT_TRUE(avatar);
    AvatarInput in;
    in.head = Pose::fromEuler({30, 0, 0}, Vec3(0, 0, 600));
    in.dv[static_cast<int>(Feature::LipBottom)] = Vec3(0, 10, 0);
    in.timeS = 10.0;
    in.visitorPresent = false;
    avatar->animate(in);
    in.visitorPresent = true;
    in.timeS = 10.2;  // half-way through the fade
    const AvatarFrame half = avatar->animate(in);
    in.timeS = 10.6;
    const AvatarFrame full = avatar->animate(in);
    const float lip = full.dv(static_cast<int>(Feature::LipBottom), 1);
    EXPECT_NEAR(lip, 10.f * avatar->retargeter().mouthScale(), 1e-4f);  // fully tracking
    EXPECT_GT(half.dv(static_cast<int>(Feature::LipBottom), 1), 0.2f * lip);
    EXPECT_LT(half.dv(static_cast<int>(Feature::LipBottom), 1), 0.8f * lip);
    EXPECT_TRUE(full.R.isApprox(in.head.R, 1e-9));
}

TEST(Avatar, FrameCpuWorkAllocatesNothing) {
    auto avatar = load();
    ASSERT_TRUE(avatar);
    std::vector<Vec3f> out(avatar->faceMesh().positions.size());
    AvatarInput in = avatarDemoInput(2.5);
    avatar->animate(in);
    const long before = test::allocations();
    for (int i = 0; i < 100; ++i) {
        in = avatarDemoInput(0.1 * i);
        const AvatarFrame f = avatar->animate(in);
        avatar->deformAvatar(f.dv, out);
        avatar->deform(in.dv, out);
    }
    EXPECT_EQ(test::allocations() - before, 0);
}

TEST(AvatarDemo, ScriptShowsEveryExpressionAndIdles) {
    EXPECT_FALSE(avatarDemoInput(0.5).visitorPresent);
    EXPECT_FALSE(avatarDemoInput(14.0).visitorPresent);
    EXPECT_TRUE(avatarDemoInput(2.5).visitorPresent);
    EXPECT_LT(avatarDemoInput(2.5).dv[static_cast<int>(Feature::MouthLeft)].y(), -4.0);   // smile
    EXPECT_GT(avatarDemoInput(4.4).dv[static_cast<int>(Feature::LipBottom)].y(), 14.0);   // open
    EXPECT_LT(avatarDemoInput(6.0).dv[static_cast<int>(Feature::LBrowInner)].y(), -7.0);  // brows
    EXPECT_NEAR(avatarDemoInput(8.8).head.euler().yaw, 30.0, 0.5);
    EXPECT_NEAR(avatarDemoInput(10.8).head.euler().yaw, -30.0, 0.5);
    EXPECT_NEAR(avatarDemoInput(2.5 + kAvatarDemoLoopS).dv[12].x(), avatarDemoInput(2.5).dv[12].x(),
                1e-9);
}

}  // namespace
}  // namespace am::render
