// Gaussian RBF deformation of the avatar mesh by its feature control vertices
// (METHOD.md section 5).
//
// Per region r (K-means over the rest mesh, seeded at the feature groups) with control
// points x_i (the control vertices of the features of group r):
//
//     F_r(x) = sum_i c_i h_i(||x - x_i||),  h_i(d) = exp(-d^2 / sigma_i^2),
//     sigma_i = sigmaWeight * max_{j != i, j in r} ||x_j - x_i||,  c = H^-1 * dv
//
// (a region with a single control point takes sigma = the distance to the nearest other
// control point of any region). Displacements are interpolated, not positions, so dv = 0
// gives the rest mesh exactly. The distance d is, by default, measured along the mesh (see
// RbfParams::geodesic): with the eyes and mouth opened, the upper and lower lips and lids
// are far apart along the surface though close in space.
//
// Seams: each vertex first takes its own region's interpolant (hard K-means labels). Then
// the vertices in a band along the region borders (Voronoi margin ||x - c_r|| - min_k
// ||x - c_k|| to the second-nearest centroid below blendMm) are replaced by the harmonic
// interpolation of the weights around them (umbrella operator over the mesh edges, Jacobi
// iterations) with every vertex outside the band and every control vertex held. So the
// displacement field ramps smoothly across a border, the control vertices still move by
// exactly dv, and vertices away from a region and its border band are not moved by it at
// all.
//
// All of that depends on the rest mesh only and is folded into one weight matrix W
// (vertices x features) at build time; a frame is D = W * dv, out = rest + D.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/features.h"
#include "core/result.h"
#include "render/kmeans.h"
#include "render/mesh.h"

namespace am::render {

struct RbfParams {
    // "weight" of sigma_i. Larger spreads a feature's motion further but conditions the
    // kernel matrices worse; 0.5 (default), 0.3 and 0.55..0.6 build within maxAmplification
    // on the MediaPipe face with geodesic distances, others may be refused at build.
    float sigmaWeight = 0.5f;
    float blendMm = 12.f;       // width of the blending band across region borders; 0: hard
    int blendIterations = 200;  // Jacobi iterations of the harmonic blend (load time only)
    // Distances along the mesh (shortest paths over its edges) instead of straight lines, so
    // that across an opening (lips, eyelids) points are far apart: lip_bottom then moves the
    // lower lip, not the upper one 0.3 mm above it. false: METHOD.md's Euclidean ||x - x_i||.
    bool geodesic = true;
    // Refuse weights whose rows' absolute sums exceed this (the worst-case amplification of
    // |dv| at a vertex; an ill-conditioned kernel matrix shows as overshoot here). 0: no check.
    float maxAmplification = 4.f;
};

// Feature displacements, row f = dv of feature f (head frame, avatar mm).
using FeatureDisplacements = Eigen::Matrix<float, kFeatureCount, 3>;

class RbfDeformer {
public:
    using Weights = Eigen::Matrix<float, Eigen::Dynamic, kFeatureCount, Eigen::RowMajor>;

    RbfDeformer() = default;

    // `regions` is K-means over `rest` with one centroid per feature group (kFeatureGroup).
    // `triangles` gives the mesh edges for the border blending.
    static Result<RbfDeformer> build(std::span<const Vec3f> rest,
                                     std::span<const uint32_t> triangles,
                                     const FeatureMap& controls, const KMeansResult& regions,
                                     const RbfParams& params);

    // A deformer from weights built before (a prepared avatar, avatar_asset.h): `w` has one
    // row per rest vertex, `labels` each vertex's region. sigma() and rbfResidual() are 0.
    static RbfDeformer fromWeights(std::vector<Vec3f> rest, Weights w, std::vector<int> labels);

    // out[i] = rest[i] + sum_f W(i, f) * dv.row(f). out.size() == vertexCount(). Allocates
    // nothing.
    void deform(const FeatureDisplacements& dv, std::span<Vec3f> out) const;
    // The displacements alone, out[i] = sum_f W(i, f) * dv.row(f).
    void displacements(const FeatureDisplacements& dv, std::span<Vec3f> out) const;

    int vertexCount() const { return static_cast<int>(rest_.size()); }
    const Weights& weights() const { return w_; }
    const std::vector<Vec3f>& rest() const { return rest_; }
    float sigma(int feature) const { return sigma_[feature]; }
    const std::vector<int>& labels() const { return labels_; }
    // Largest |k_r(x_i) H_r^-1 - e_i| over the control vertices (double precision): the RBF
    // solve's residual, 0 up to rounding.
    float rbfResidual() const { return crossTalk_; }
    // max over vertices of sum_f |W(v, f)|.
    float amplification() const { return amplification_; }

private:
    std::vector<Vec3f> rest_;
    Weights w_;
    std::array<float, kFeatureCount> sigma_{};
    std::vector<int> labels_;
    float crossTalk_ = 0;
    float amplification_ = 0;
    // Per vertex: its row of W is all zero (a part not joined to the face), so deform()
    // copies its rest position instead of multiplying.
    std::vector<uint8_t> rigid_;
    void markRigid();
};

}  // namespace am::render
