// K-means clustering of the avatar's vertices into sub-regions, seeded at the feature groups.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "core/features.h"
#include "render/mesh.h"

namespace am::render {

// The feature groups that seed the regions (METHOD.md section 5): each eye with its brow,
// the mouth (with the jaw, which K-means adds), the nose (with the cheeks).
enum class FeatureGroup : int { RightEyeBrow, LeftEyeBrow, Mouth, Nose };
inline constexpr int kGroupCount = 4;
inline constexpr std::array<int, kFeatureCount> kFeatureGroup = {
    0, 0, 0, 0,  // r_eye_*
    1, 1, 1, 1,  // l_eye_*
    0, 0, 1, 1,  // r_brow_outer r_brow_inner l_brow_outer l_brow_inner
    2, 2, 2, 2,  // mouth_right mouth_left lip_top lip_bottom
    3,           // nose_tip
};

struct KMeansResult {
    std::vector<Vec3f> centroids;
    std::vector<int> labels;  // per point, index into centroids (the nearest centroid)
    int iterations = 0;       // Lloyd iterations run until no label changed (or the cap)
};

// Lloyd's algorithm from the given seeds; a cluster that empties keeps its last centroid.
// `weights` (empty: all 1) weigh the points in the centroid means. Deterministic.
KMeansResult kmeans(std::span<const Vec3f> points, std::span<const Vec3f> seeds,
                    int maxIterations = 100, std::span<const float> weights = {});

// The avatar's regions: K-means over the rest vertices seeded at featureGroupSeeds(), with
// each control vertex weighing `controlWeight` points, which keeps every region's centroid
// near its features (unweighted, the nose region drifts onto the upper lip and puts
// lip_top on its border).
KMeansResult avatarRegions(std::span<const Vec3f> positions, const FeatureMap& map,
                           float controlWeight = 100.f);

// The seeds of kFeatureGroup: the mean of each group's control vertices.
std::vector<Vec3f> featureGroupSeeds(std::span<const Vec3f> positions, const FeatureMap& map);

}  // namespace am::render
