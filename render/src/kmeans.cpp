#include "render/kmeans.h"

#include <limits>

namespace am::render {

namespace {

int nearest(const Vec3f& p, const std::vector<Vec3f>& centroids) {
    int best = 0;
    float bestD = std::numeric_limits<float>::max();
    for (size_t k = 0; k < centroids.size(); ++k) {
        const float d = (p - centroids[k]).squaredNorm();
        if (d < bestD) {
            bestD = d;
            best = static_cast<int>(k);
        }
    }
    return best;
}

}  // namespace

KMeansResult kmeans(std::span<const Vec3f> points, std::span<const Vec3f> seeds, int maxIterations,
                    std::span<const float> weights) {
    KMeansResult r;
    r.centroids.assign(seeds.begin(), seeds.end());
    r.labels.assign(points.size(), -1);
    if (seeds.empty()) return r;
    std::vector<Eigen::Vector3d> sums(seeds.size());
    std::vector<double> counts(seeds.size());
    for (r.iterations = 0; r.iterations < maxIterations;) {
        bool changed = false;
        for (size_t i = 0; i < points.size(); ++i) {
            const int k = nearest(points[i], r.centroids);
            if (k != r.labels[i]) {
                r.labels[i] = k;
                changed = true;
            }
        }
        ++r.iterations;
        if (!changed) break;
        for (auto& s : sums) s.setZero();
        std::fill(counts.begin(), counts.end(), 0.0);
        for (size_t i = 0; i < points.size(); ++i) {
            const double wi = weights.empty() ? 1.0 : weights[i];
            sums[r.labels[i]] += wi * points[i].cast<double>();
            counts[r.labels[i]] += wi;
        }
        for (size_t k = 0; k < seeds.size(); ++k)
            if (counts[k] > 0) r.centroids[k] = (sums[k] / counts[k]).cast<float>();
    }
    return r;
}

std::vector<Vec3f> featureGroupSeeds(std::span<const Vec3f> positions, const FeatureMap& map) {
    std::vector<Vec3f> seeds(kGroupCount, Vec3f::Zero());
    std::array<int, kGroupCount> counts{};
    for (int f = 0; f < kFeatureCount; ++f) {
        seeds[kFeatureGroup[f]] += positions[map.vertex[f]];
        ++counts[kFeatureGroup[f]];
    }
    for (int g = 0; g < kGroupCount; ++g) seeds[g] /= static_cast<float>(counts[g]);
    return seeds;
}

KMeansResult avatarRegions(std::span<const Vec3f> positions, const FeatureMap& map,
                           float controlWeight) {
    std::vector<float> w(positions.size(), 1.f);
    for (int v : map.vertex) w[v] = controlWeight;
    return kmeans(positions, featureGroupSeeds(positions, map), 100, w);
}

}  // namespace am::render
