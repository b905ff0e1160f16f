#include "render/rbf.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace am::render {

namespace {

// Control points nearer than this (mm) to each other are taken to coincide.
constexpr double kMinSigmaMm = 1e-6;

// Shortest-path distances over the mesh edges from `source` to every vertex (infinity where
// unreachable).
std::vector<double> edgeDistances(std::span<const Vec3f> pos,
                                  const std::vector<std::vector<std::pair<int, double>>>& adj,
                                  int source) {
    std::vector<double> dist(pos.size(), std::numeric_limits<double>::infinity());
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    dist[source] = 0;
    queue.push({0.0, source});
    while (!queue.empty()) {
        auto [d, v] = queue.top();
        queue.pop();
        if (d > dist[v]) continue;
        for (auto [u, len] : adj[v])
            if (d + len < dist[u]) {
                dist[u] = d + len;
                queue.push({dist[u], u});
            }
    }
    return dist;
}

// Distances from each feature's control vertex: over the mesh edges (geodesic) or straight.
class ControlDistance {
public:
    Status init(std::span<const Vec3f> rest, std::span<const uint32_t> triangles,
                const FeatureMap& controls, bool geodesic) {
        rest_ = rest;
        controls_ = &controls;
        geodesic_ = geodesic;
        if (!geodesic) return {};
        if (triangles.empty()) return fail("rbf: geodesic distances need the mesh triangles");
        const int n = static_cast<int>(rest.size());
        std::vector<std::vector<std::pair<int, double>>> adj(n);
        for (auto [a, b] : uniqueEdges(triangles)) {
            const double len = (rest[a] - rest[b]).norm();
            adj[a].push_back({b, len});
            adj[b].push_back({a, len});
        }
        for (int f = 0; f < kFeatureCount; ++f)
            geo_.push_back(edgeDistances(rest, adj, controls.vertex[f]));
        return {};
    }
    // From feature f's control vertex to vertex v.
    double operator()(int f, int v) const {
        return geodesic_
                   ? geo_[f][v]
                   : (rest_[v].cast<double>() - rest_[controls_->vertex[f]].cast<double>()).norm();
    }

private:
    std::span<const Vec3f> rest_;
    const FeatureMap* controls_ = nullptr;
    bool geodesic_ = false;
    std::vector<std::vector<double>> geo_;
};

using Members = std::array<std::vector<int>, kGroupCount>;
using KernelInverses = std::array<Eigen::MatrixXd, kGroupCount>;

// sigma_i: sigmaWeight times the farthest other control of i's region, or the nearest other
// control when i is alone in its region.
Status regionSigmas(const ControlDistance& dist, const FeatureMap& controls, const Members& members,
                    double sigmaWeight, std::array<float, kFeatureCount>& sigma) {
    for (int f = 0; f < kFeatureCount; ++f) {
        const auto& m = members[kFeatureGroup[f]];
        double far = 0, nearestOther = std::numeric_limits<double>::max();
        for (int g : m)
            if (g != f) far = std::max(far, dist(f, controls.vertex[g]));
        for (int g = 0; g < kFeatureCount; ++g)
            if (g != f) nearestOther = std::min(nearestOther, dist(f, controls.vertex[g]));
        const double s = m.size() > 1 ? sigmaWeight * far : nearestOther;
        if (!(s > kMinSigmaMm) || !std::isfinite(s))
            return fail("rbf: control points of " + std::string(kFeatureNames[f]) +
                        " coincide or are not connected (sigma " + std::to_string(s) + ")");
        sigma[f] = static_cast<float>(s);
    }
    return {};
}

// Per region: H^-1 (H_ji = h_i(||x_j - x_i||)).
Status inverseKernels(const ControlDistance& dist, const FeatureMap& controls,
                      const Members& members, const std::array<float, kFeatureCount>& sigma,
                      KernelInverses& hInv) {
    for (int r = 0; r < kGroupCount; ++r) {
        const auto& m = members[r];
        const int k = static_cast<int>(m.size());
        Eigen::MatrixXd h(k, k);
        for (int j = 0; j < k; ++j)
            for (int i = 0; i < k; ++i) {
                const double s = sigma[m[i]];
                const double dji = dist(m[i], controls.vertex[m[j]]);
                h(j, i) = std::exp(-dji * dji / (s * s));
            }
        Eigen::FullPivLU<Eigen::MatrixXd> lu(h);
        if (!lu.isInvertible())
            return fail("rbf: kernel matrix of region " + std::to_string(r) +
                        " is singular (raise or lower the sigma weight)");
        hInv[r] = lu.inverse();
    }
    return {};
}

// Hard-region weights: W(x, f) = (k_r(x) H_r^-1)_f for the features f of x's region r.
Status hardRegionWeights(int n, const ControlDistance& dist, const KMeansResult& regions,
                         const Members& members, const std::array<float, kFeatureCount>& sigma,
                         const KernelInverses& hInv, Eigen::MatrixXd& w) {
    w = Eigen::MatrixXd::Zero(n, kFeatureCount);
    for (int v = 0; v < n; ++v) {
        const int r = regions.labels[v];
        if (r < 0 || r >= kGroupCount)
            return fail("rbf: vertex " + std::to_string(v) + " has no region");
        const auto& m = members[r];
        const int k = static_cast<int>(m.size());
        Eigen::RowVectorXd kr(k);
        for (int i = 0; i < k; ++i) {
            const double s = sigma[m[i]];
            const double dr = dist(m[i], v);
            kr(i) = std::isfinite(dr) ? std::exp(-dr * dr / (s * s)) : 0.0;
        }
        const Eigen::RowVectorXd wr = kr * hInv[r];
        for (int i = 0; i < k; ++i) w(v, m[i]) = wr(i);
    }
    return {};
}

// The control vertices take exactly their own feature: k_r(x_i) H^-1 = e_i up to
// rounding, which the returned residual records (a wrong kernel matrix would show here).
// `fixed` marks them.
double pinControls(const FeatureMap& controls, Eigen::MatrixXd& w, std::vector<bool>& fixed) {
    double residual = 0;
    for (int f = 0; f < kFeatureCount; ++f)
        for (int g = 0; g < kFeatureCount; ++g)
            residual =
                std::max(residual, std::abs(w(controls.vertex[f], g) - (f == g ? 1.0 : 0.0)));
    for (int f = 0; f < kFeatureCount; ++f) {
        w.row(controls.vertex[f]).setZero();
        w(controls.vertex[f], f) = 1.0;
        fixed[controls.vertex[f]] = true;
    }
    return residual;
}

// Blending across borders: the vertices within blendMm of a region border (by the
// Voronoi margin ||x - c_r|| - min_k ||x - c_k|| to the second-nearest centroid) are
// replaced by the harmonic interpolation (umbrella operator over mesh edges) of the
// weights around them, with the control vertices and every vertex outside the band held.
void blendBorders(std::span<const Vec3f> rest, std::span<const uint32_t> triangles,
                  const KMeansResult& regions, const std::vector<bool>& fixed,
                  const RbfParams& params, Eigen::MatrixXd& w) {
    const int n = static_cast<int>(rest.size());
    std::vector<bool> band(n, false);
    for (int v = 0; v < n; ++v) {
        double first = std::numeric_limits<double>::max(), second = first;
        for (int r = 0; r < kGroupCount; ++r) {
            const double dr = (rest[v] - regions.centroids[r]).norm();
            if (dr < first) {
                second = first;
                first = dr;
            } else if (dr < second) {
                second = dr;
            }
        }
        band[v] = !fixed[v] && second - first < params.blendMm;
    }
    std::vector<std::vector<int>> nbr(n);
    for (auto [a, b] : uniqueEdges(triangles)) {
        nbr[a].push_back(b);
        nbr[b].push_back(a);
    }
    Eigen::MatrixXd next = w;
    for (int it = 0; it < params.blendIterations; ++it) {
        for (int v = 0; v < n; ++v) {
            if (!band[v] || nbr[v].empty()) continue;
            Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(kFeatureCount);
            for (int u : nbr[v]) sum += w.row(u);
            next.row(v) = sum / static_cast<double>(nbr[v].size());
        }
        w.swap(next);
        next = w;
    }
}

}  // namespace

Result<RbfDeformer> RbfDeformer::build(std::span<const Vec3f> rest,
                                       std::span<const uint32_t> triangles,
                                       const FeatureMap& controls, const KMeansResult& regions,
                                       const RbfParams& params) {
    const int n = static_cast<int>(rest.size());
    if (n == 0) return fail("rbf: empty mesh");
    if (static_cast<int>(regions.centroids.size()) != kGroupCount ||
        static_cast<int>(regions.labels.size()) != n)
        return fail("rbf: regions do not match the mesh (need one centroid per feature group)");
    if (!(params.sigmaWeight > 0)) return fail("rbf: sigma weight must be > 0");
    if (params.blendMm < 0) return fail("rbf: blend width must be >= 0");
    for (int f = 0; f < kFeatureCount; ++f)
        if (controls.vertex[f] < 0 || controls.vertex[f] >= n)
            return fail("rbf: control vertex of " + std::string(kFeatureNames[f]) +
                        " out of range");

    RbfDeformer d;
    d.rest_.assign(rest.begin(), rest.end());
    d.labels_ = regions.labels;
    ControlDistance dist;
    if (Status st = dist.init(rest, triangles, controls, params.geodesic); !st)
        return fail(st.error());

    Members members;
    for (int f = 0; f < kFeatureCount; ++f) members[kFeatureGroup[f]].push_back(f);
    if (Status st = regionSigmas(dist, controls, members, params.sigmaWeight, d.sigma_); !st)
        return fail(st.error());
    KernelInverses hInv;
    if (Status st = inverseKernels(dist, controls, members, d.sigma_, hInv); !st)
        return fail(st.error());
    Eigen::MatrixXd w;
    if (Status st = hardRegionWeights(n, dist, regions, members, d.sigma_, hInv, w); !st)
        return fail(st.error());
    std::vector<bool> fixed(n, false);
    d.crossTalk_ = static_cast<float>(pinControls(controls, w, fixed));
    if (params.blendMm > 0 && !triangles.empty())
        blendBorders(rest, triangles, regions, fixed, params, w);

    d.w_ = w.cast<float>();
    d.markRigid();
    for (int v = 0; v < n; ++v)
        d.amplification_ = std::max(d.amplification_, d.w_.row(v).cwiseAbs().sum());
    if (params.maxAmplification > 0 && d.amplification_ > params.maxAmplification)
        return fail("rbf: sigma weight " + std::to_string(params.sigmaWeight) +
                    " makes the interpolation overshoot (weights sum to " +
                    std::to_string(d.amplification_) + " > " +
                    std::to_string(params.maxAmplification) + " at a vertex); use 0.5 or 0.3");
    return d;
}

void RbfDeformer::displacements(const FeatureDisplacements& dv, std::span<Vec3f> out) const {
    const int n = std::min<int>(static_cast<int>(out.size()), vertexCount());
    const Eigen::Matrix<float, 3, kFeatureCount> dvT = dv.transpose();
    for (int v = 0; v < n; ++v) {
        if (rigid_[size_t(v)])
            out[v].setZero();
        else
            out[v].noalias() = dvT * w_.row(v).transpose();
    }
}

void RbfDeformer::markRigid() {
    rigid_.resize(size_t(w_.rows()));
    for (Eigen::Index v = 0; v < w_.rows(); ++v)
        rigid_[size_t(v)] = (w_.row(v).array() == 0.f).all();
}

RbfDeformer RbfDeformer::fromWeights(std::vector<Vec3f> rest, Weights w, std::vector<int> labels) {
    RbfDeformer d;
    d.rest_ = std::move(rest);
    d.w_ = std::move(w);
    d.labels_ = std::move(labels);
    if (d.w_.rows() > 0) d.amplification_ = d.w_.cwiseAbs().rowwise().sum().maxCoeff();
    d.markRigid();
    return d;
}

void RbfDeformer::deform(const FeatureDisplacements& dv, std::span<Vec3f> out) const {
    const size_t n = std::min(out.size(), rest_.size());
    // Each feature's dv as four lanes (x, y, z, 0), so that a vertex is 17 vector
    // multiply-adds by its weights; locals, so that the stores to `out` do not make the
    // compiler reload the members every vertex.
    std::array<Eigen::Vector4f, kFeatureCount> d;
    for (int f = 0; f < kFeatureCount; ++f) d[size_t(f)] << dv(f, 0), dv(f, 1), dv(f, 2), 0.f;
    const Vec3f* rest = rest_.data();
    const uint8_t* rigid = rigid_.data();
    const float* w = w_.data();  // row-major, kFeatureCount a vertex
    Vec3f* o = out.data();
    for (size_t v = 0; v < n; ++v, w += kFeatureCount) {
        if (rigid[v]) {
            o[v] = rest[v];
            continue;
        }
        Eigen::Vector4f acc = d[0] * w[0];
        for (int f = 1; f < kFeatureCount; ++f) acc += d[size_t(f)] * w[f];
        o[v] = rest[v] + acc.head<3>();
    }
}

}  // namespace am::render
