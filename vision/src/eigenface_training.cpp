// The eigenface basis's training (avatar-tool train-eigenfaces): PCA of the face patches
// through their Gram matrix, then the template weights' k-means. Apart from the scoring so
// that the firmware, which only scores, does not link it.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "vision/eigenface.h"

namespace am::vision {

Result<Eigenfaces> Eigenfaces::train(const std::vector<std::vector<float>>& faces, int size, int k,
                                     int templates, uint16_t flags, const BoxF& inner) {
    const int n = size * size;
    const int m = static_cast<int>(faces.size());
    if (size < 8 || size > 128) return fail("eigenfaces: patch size must be 8..128");
    if (m < 3) return fail("eigenfaces: need at least 3 training faces, got " + std::to_string(m));
    for (const auto& f : faces)
        if (static_cast<int>(f.size()) != n)
            return fail("eigenfaces: a training face has the wrong size");
    k = std::clamp(k, 1, m - 1);
    templates = std::clamp(templates, 1, m);

    Eigen::MatrixXd A(n, m);
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < n; ++i) A(i, j) = faces[j][i];
    const Eigen::VectorXd mean = A.rowwise().mean();
    A.colwise() -= mean;
    // PCA through the smaller of the m x m Gram matrix (Turk & Pentland: A^T A v = l v,
    // u = A v / |A v|) and the n x n covariance A A^T (when there are more faces than pixels,
    // e.g. 16x16 patches of the 788 shipped training faces).
    Eigenfaces e;
    e.size_ = size;
    e.count_ = k;
    e.flags_ = flags;
    e.inner_ = inner;
    e.mean_.resize(n);
    for (int i = 0; i < n; ++i) e.mean_[i] = static_cast<float>(mean[i]);
    e.basis_.resize(static_cast<size_t>(k) * n);
    e.eigenvalues_.resize(k);
    const bool gram = m <= n;
    const Eigen::MatrixXd G =
        gram ? Eigen::MatrixXd(A.transpose() * A) : Eigen::MatrixXd(A * A.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(G);
    if (solver.info() != Eigen::Success) return fail("eigenfaces: eigen decomposition failed");
    const Eigen::VectorXd& lambda = solver.eigenvalues();  // ascending
    const int dims = static_cast<int>(lambda.size());
    for (int c = 0; c < k; ++c) {
        const int col = dims - 1 - c;
        const double l = lambda[col];
        if (l <= 1e-9) return fail("eigenfaces: training faces span fewer than K dimensions");
        Eigen::VectorXd u = gram ? Eigen::VectorXd(A * solver.eigenvectors().col(col))
                                 : Eigen::VectorXd(solver.eigenvectors().col(col));
        u.normalize();
        for (int i = 0; i < n; ++i)
            e.basis_[static_cast<size_t>(c) * n + i] = static_cast<float>(u[i]);
        e.eigenvalues_[c] = static_cast<float>(l / (m - 1));
    }
    // Quantise now, so the trained object is exactly what a reload gives.
    auto reloaded = fromBytes(e.toBytes(), "eigenfaces");
    if (!reloaded) return reloaded;
    e = std::move(*reloaded);

    // Weights of the training faces, then k-means (fixed, deterministic seeding).
    std::vector<float> W(static_cast<size_t>(m) * k);
    for (int j = 0; j < m; ++j) {
        e.score(faces[j], k, std::span<float>(W).subspan(static_cast<size_t>(j) * k, k));
    }
    std::vector<float> C(static_cast<size_t>(templates) * k);
    for (int t = 0; t < templates; ++t) {
        const int src = static_cast<int>((static_cast<long long>(t) * m) / templates);
        std::copy_n(W.begin() + static_cast<std::ptrdiff_t>(src) * k, k,
                    C.begin() + static_cast<std::ptrdiff_t>(t) * k);
    }
    std::vector<int> assign(m, 0);
    for (int iter = 0; iter < 30; ++iter) {
        for (int j = 0; j < m; ++j) {
            float best = std::numeric_limits<float>::max();
            for (int t = 0; t < templates; ++t) {
                float d = 0;
                for (int i = 0; i < k; ++i) {
                    const float q =
                        W[static_cast<size_t>(j) * k + i] - C[static_cast<size_t>(t) * k + i];
                    d += q * q;
                }
                if (d < best) {
                    best = d;
                    assign[j] = t;
                }
            }
        }
        std::vector<double> sum(static_cast<size_t>(templates) * k, 0.0);
        std::vector<int> cnt(templates, 0);
        for (int j = 0; j < m; ++j) {
            ++cnt[assign[j]];
            for (int i = 0; i < k; ++i)
                sum[static_cast<size_t>(assign[j]) * k + i] += W[static_cast<size_t>(j) * k + i];
        }
        for (int t = 0; t < templates; ++t)
            if (cnt[t] > 0)
                for (int i = 0; i < k; ++i)
                    C[static_cast<size_t>(t) * k + i] =
                        static_cast<float>(sum[static_cast<size_t>(t) * k + i] / cnt[t]);
    }
    e.templates_ = std::move(C);
    return e;
}

}  // namespace am::vision
