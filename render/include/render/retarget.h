// Retargeting the visitor's feature displacements onto the avatar (METHOD.md section 5).
#pragma once

#include <array>
#include <span>

#include "core/features.h"
#include "core/pose.h"
#include "render/rbf.h"

namespace am::render {

// Config: [avatar.retarget] (see the report / config docs). Per feature f (core/features.h
// order): the avatar displacement is clamp_norm(gain[f] * s_group * dv_visitor[f], limitMm[f])
// with s_group = avatar eye distance / visitorEyeDistanceMm for eyes, brows and nose, and
// avatar mouth width / visitorMouthWidthMm for the mouth.
struct RetargetParams {
    std::array<float, kFeatureCount> gain = filled(1.0f);        // 0 .. 3
    std::array<float, kFeatureCount> limitMm = defaultLimits();  // 0 .. 25, avatar mm
    float visitorEyeDistanceMm = 63.f;  // between the eye centres; 40 .. 90
    float visitorMouthWidthMm = 50.f;   // corner to corner at rest; 30 .. 80
    // How far a visitor's lids come together as the eye shuts (eye_top's travel down plus
    // eye_bottom's up, visitor mm), from which Retargeter::eyeClosure() reads a shut eye: a
    // typical adult's, as the tests' closed eye (not measured on the tracker's dv); 4 .. 15
    float visitorEyeOpeningMm = 7.f;
    // The mirror convention (see avatar.h): true draws the avatar as the visitor's mirror
    // image, like the mirrored camera inset.
    bool mirror = true;

    static constexpr std::array<float, kFeatureCount> filled(float v) {
        std::array<float, kFeatureCount> a{};
        for (float& x : a) x = v;
        return a;
    }
    static constexpr std::array<float, kFeatureCount> defaultLimits() {
        // clang-format off
        return {1.5f, 1.5f, 6, 4,  1.5f, 1.5f, 6, 4,  10, 10, 10, 10,  10, 10, 6, 16,  4};
        // clang-format on
    }
};

// Keeps the lids and lips from passing through each other (a noisy tracker can report that):
// the lips, shut at rest, never close further (lip_bottom.y - lip_top.y >= 0) and an upper
// lid moves at most to its lower lid (eye_bottom.y - eye_top.y >= -eyeOpeningMm), by moving
// both points of a pair half-way. Head frame, y down.
void constrainOpenings(FeatureDisplacements& dv, const std::array<float, 2>& eyeOpeningMm);

class Retargeter {
public:
    Retargeter() = default;
    // avatarEyeDistanceMm / avatarMouthWidthMm are measured on the avatar's rest mesh, and
    // eyeOpeningMm (right, left) is its lids' rest distance (for constrainOpenings()).
    Retargeter(const RetargetParams& params, float avatarEyeDistanceMm, float avatarMouthWidthMm,
               std::array<float, 2> eyeOpeningMm = {1e9f, 1e9f});

    // Visitor dv (head frame, visitor mm) to avatar dv (head frame, avatar mm): scale, gain,
    // limit, then constrainOpenings(). No allocation.
    void apply(const std::array<Vec3, kFeatureCount>& visitorDv, FeatureDisplacements& out) const;

    // How far eye `eye` (0 right, 1 left) is shut in avatar dv `dv` (apply()'s out, or the
    // idle blink's): 0 open .. 1 shut, the lids' coming together (eye_top down, eye_bottom
    // up) over closedEyeTravel(). A visitor's shut eye gives 1 on any avatar, however far its
    // mesh's lids can travel; a raised lid gives 0.
    float eyeClosure(const FeatureDisplacements& dv, int eye) const;
    // The lids' coming together, avatar mm, that a visitor's shut eye (visitorEyeOpeningMm)
    // gives after retargeting: scaled and limited as eye_top is, and at most the avatar's
    // rest opening (constrainOpenings()).
    float closedEyeTravel(int eye) const { return closedEyeTravelMm_[size_t(eye)]; }

    const RetargetParams& params() const { return params_; }
    float eyeScale() const { return eyeScale_; }
    float mouthScale() const { return mouthScale_; }

private:
    RetargetParams params_;
    float eyeScale_ = 1;
    float mouthScale_ = 1;
    std::array<float, 2> eyeOpeningMm_{1e9f, 1e9f};
    std::array<float, 2> closedEyeTravelMm_{};
};

// The avatar's eye distance (between the means of each eye's four points) and mouth width
// (corner to corner) on a mesh, in its units.
float eyeDistance(std::span<const Vec3f> positions, const FeatureMap& map);
float mouthWidth(std::span<const Vec3f> positions, const FeatureMap& map);

}  // namespace am::render
