#include "render/retarget.h"

#include <algorithm>

#include "render/kmeans.h"

namespace am::render {

void constrainOpenings(FeatureDisplacements& dv, const std::array<float, 2>& eyeOpeningMm) {
    auto keepApart = [&](Feature top, Feature bottom, float minGap) {
        const int t = static_cast<int>(top), b = static_cast<int>(bottom);
        const float gap = dv(b, 1) - dv(t, 1);
        if (gap < minGap) {
            const float half = 0.5f * (minGap - gap);
            dv(t, 1) -= half;
            dv(b, 1) += half;
        }
    };
    keepApart(Feature::LipTop, Feature::LipBottom, 0.f);
    keepApart(Feature::REyeTop, Feature::REyeBottom, -eyeOpeningMm[0]);
    keepApart(Feature::LEyeTop, Feature::LEyeBottom, -eyeOpeningMm[1]);
}

Retargeter::Retargeter(const RetargetParams& params, float avatarEyeDistanceMm,
                       float avatarMouthWidthMm, std::array<float, 2> eyeOpeningMm)
    : params_(params),
      eyeScale_(params.visitorEyeDistanceMm > 0 ? avatarEyeDistanceMm / params.visitorEyeDistanceMm
                                                : 1.f),
      mouthScale_(params.visitorMouthWidthMm > 0 ? avatarMouthWidthMm / params.visitorMouthWidthMm
                                                 : 1.f),
      eyeOpeningMm_(eyeOpeningMm) {
    for (int e = 0; e < 2; ++e) {
        const int top = static_cast<int>(e == 0 ? Feature::REyeTop : Feature::LEyeTop);
        const float travel = params_.visitorEyeOpeningMm * params_.gain[top] * eyeScale_;
        closedEyeTravelMm_[size_t(e)] =
            std::max(0.f, std::min({travel, params_.limitMm[top], eyeOpeningMm_[size_t(e)]}));
    }
}

void Retargeter::apply(const std::array<Vec3, kFeatureCount>& visitorDv,
                       FeatureDisplacements& out) const {
    for (int f = 0; f < kFeatureCount; ++f) {
        const bool mouth = kFeatureGroup[f] == static_cast<int>(FeatureGroup::Mouth);
        Eigen::Vector3f d =
            visitorDv[f].cast<float>() * (params_.gain[f] * (mouth ? mouthScale_ : eyeScale_));
        if (!d.allFinite()) d.setZero();
        const float len = d.norm();
        const float limit = std::max(0.f, params_.limitMm[f]);
        if (len > limit) d *= limit / len;
        out.row(f) = d.transpose();
    }
    constrainOpenings(out, eyeOpeningMm_);
}

float Retargeter::eyeClosure(const FeatureDisplacements& dv, int eye) const {
    const int top = static_cast<int>(eye == 0 ? Feature::REyeTop : Feature::LEyeTop);
    const float travel = closedEyeTravelMm_[size_t(eye)];
    if (!(travel > 1e-3f)) return 0.f;  // no travel (gain 0): the lids never move
    const float share = (dv(top, 1) - dv(top + 1, 1)) / travel;  // y down: top down, bottom up
    return share > 0 ? std::min(share, 1.f) : 0.f;               // (NaN: open)
}

namespace {
Vec3f eyeCentre(std::span<const Vec3f> p, const FeatureMap& m, int first) {
    Vec3f c = Vec3f::Zero();
    for (int k = 0; k < 4; ++k) c += p[m.vertex[first + k]];
    return c / 4.f;
}
}  // namespace

float eyeDistance(std::span<const Vec3f> positions, const FeatureMap& map) {
    return (eyeCentre(positions, map, static_cast<int>(Feature::REyeOuter)) -
            eyeCentre(positions, map, static_cast<int>(Feature::LEyeOuter)))
        .norm();
}

float mouthWidth(std::span<const Vec3f> positions, const FeatureMap& map) {
    return (positions[map.vertex[static_cast<int>(Feature::MouthRight)]] -
            positions[map.vertex[static_cast<int>(Feature::MouthLeft)]])
        .norm();
}

}  // namespace am::render
