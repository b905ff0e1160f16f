// Affine refinement of a converged LK window (inverse compositional, Baker & Matthews 2004).
//
// The window pixel at centred template coordinates (u, v) maps to A (u, v) + c in the next
// frame. Steepest-descent images SD = [gx u, gy u, gx v, gy v, gx, gy] (in doubled integer
// coordinates U = 2u, V = 2v so that every sum is an exact int64), H = sum SD^T SD once, then
// per iteration b = sum SD^T (J(A u + c) - T(u)), dp = H^-1 b, and W <- W o W(dp)^-1.
// Positions are formed in integers (A, c in fixed point), the 6x6 solve and the 2x2 update in
// double with floating-point contraction off, so x86-64 and aarch64 agree bit for bit.
#include <array>
#include <cmath>
#include <cstdint>

#include "lk.h"

namespace am::vision {
namespace {

using Mat6 = std::array<std::array<double, 6>, 6>;
using Vec6 = std::array<double, 6>;

// Cholesky solve of H x = b (H symmetric positive definite); false if H is not.
__attribute__((optimize("fp-contract=off"))) bool solve6(Mat6 h, Vec6 b, Vec6& x) {
    for (int j = 0; j < 6; ++j) {
        double d = h[j][j];
        for (int k = 0; k < j; ++k) d -= h[j][k] * h[j][k];
        if (!(d > 0)) return false;
        const double l = std::sqrt(d);
        h[j][j] = l;
        for (int i = j + 1; i < 6; ++i) {
            double s = h[i][j];
            for (int k = 0; k < j; ++k) s -= h[i][k] * h[j][k];
            h[i][j] = s / l;
        }
    }
    for (int i = 0; i < 6; ++i) {
        double s = b[i];
        for (int k = 0; k < i; ++k) s -= h[i][k] * b[k];
        b[i] = s / h[i][i];
    }
    for (int i = 5; i >= 0; --i) {
        double s = b[i];
        for (int k = i + 1; k < 6; ++k) s -= h[k][i] * b[k];
        b[i] = s / h[i][i];
    }
    x = b;
    return true;
}

struct Affine {
    double a11 = 1, a12 = 0, a21 = 0, a22 = 1, cx = 0, cy = 0;
};

// W <- W o W(dp)^-1 with W(dp)(u) = (I + D) u + d, D = [dp0 dp2; dp1 dp3], d = (dp4, dp5).
__attribute__((optimize("fp-contract=off"))) bool compose(Affine& w, const Vec6& dp) {
    const double m11 = 1 + dp[0], m12 = dp[2], m21 = dp[1], m22 = 1 + dp[3];
    const double det = m11 * m22 - m12 * m21;
    if (!(std::abs(det) > 1e-6)) return false;
    const double i11 = m22 / det, i12 = -m12 / det, i21 = -m21 / det, i22 = m11 / det;
    Affine n;
    n.a11 = w.a11 * i11 + w.a12 * i21;
    n.a12 = w.a11 * i12 + w.a12 * i22;
    n.a21 = w.a21 * i11 + w.a22 * i21;
    n.a22 = w.a21 * i12 + w.a22 * i22;
    n.cx = w.cx - (n.a11 * dp[4] + n.a12 * dp[5]);
    n.cy = w.cy - (n.a21 * dp[4] + n.a22 * dp[5]);
    w = n;
    return true;
}

inline int clampi(int v, int lo, int hi) {
    return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace

__attribute__((optimize("fp-contract=off"))) bool LkTracker::refineAffine(GrayView next, double& cx,
                                                                          double& cy) {
    const int w = params_.windowSize, h = params_.windowSize, wp = wp_;
    const int cols = next.width(), rows = next.height();
    // Steepest descent images and H (exact integers).
    int64_t hi[6][6] = {};
    for (int y = 0; y < h; ++y) {
        const int V = 2 * y - (h - 1);
        for (int x = 0; x < w; ++x) {
            const int U = 2 * x - (w - 1);
            const int64_t gxv = gx_[static_cast<size_t>(y * wp + x)],
                          gyv = gy_[static_cast<size_t>(y * wp + x)];
            const int64_t sd[6] = {gxv * U, gyv * U, gxv * V, gyv * V, 2 * gxv, 2 * gyv};
            for (int i = 0; i < 6; ++i)
                for (int j = i; j < 6; ++j) hi[i][j] += sd[i] * sd[j];
        }
    }
    Mat6 H{};
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) H[i][j] = static_cast<double>(i <= j ? hi[i][j] : hi[j][i]);

    Affine warp;
    warp.cx = cx;
    warp.cy = cy;
    const double half = (w - 1) * 0.5;
    const double eps = params_.epsilon;
    for (int it = 0; it < params_.maxIterations; ++it) {
        // The warp in fixed point: A in 1/65536, c in 1/131072 pixel (U, V are doubled).
        const int64_t q11 = std::llround(warp.a11 * 65536.0),
                      q12 = std::llround(warp.a12 * 65536.0);
        const int64_t q21 = std::llround(warp.a21 * 65536.0),
                      q22 = std::llround(warp.a22 * 65536.0);
        const int64_t qcx = std::llround(warp.cx * 131072.0),
                      qcy = std::llround(warp.cy * 131072.0);
        int64_t b[6] = {};
        for (int y = 0; y < h; ++y) {
            const int V = 2 * y - (h - 1);
            for (int x = 0; x < w; ++x) {
                const int U = 2 * x - (w - 1);
                const int64_t fx = (qcx + q11 * U + q12 * V + 256) >> 9;  // 1/256 pixel
                const int64_t fy = (qcy + q21 * U + q22 * V + 256) >> 9;
                const BilinearTap t = bilinearTapFixed(fx, fy);
                const int x0 = clampi(t.x, 0, cols - 1), x1 = clampi(t.x + 1, 0, cols - 1);
                const int y0 = clampi(t.y, 0, rows - 1), y1 = clampi(t.y + 1, 0, rows - 1);
                const uint8_t* r0 = next.row(y0);
                const uint8_t* r1 = next.row(y1);
                const int j =
                    (t.w00 * r0[x0] + t.w01 * r0[x1] + t.w10 * r1[x0] + t.w11 * r1[x1] + 4) >> 3;
                const int64_t e = j - ival_[static_cast<size_t>(y * wp + x)];
                const int64_t gxv = gx_[static_cast<size_t>(y * wp + x)],
                              gyv = gy_[static_cast<size_t>(y * wp + x)];
                b[0] += gxv * U * e;
                b[1] += gyv * U * e;
                b[2] += gxv * V * e;
                b[3] += gyv * V * e;
                b[4] += 2 * gxv * e;
                b[5] += 2 * gyv * e;
            }
        }
        Vec6 rhs, dp;
        for (int i = 0; i < 6; ++i)
            rhs[i] = 2.0 * static_cast<double>(b[i]);  // dp = 2 H_int^-1 b_int
        if (!solve6(H, rhs, dp) || !compose(warp, dp)) return false;
        // Implausible warps (more than 30 % deformation or a jump of half a window): keep the
        // translation result.
        if (!(std::abs(warp.a11 - 1) < 0.3 && std::abs(warp.a22 - 1) < 0.3 &&
              std::abs(warp.a12) < 0.3 && std::abs(warp.a21) < 0.3 &&
              std::abs(warp.cx - cx) < half && std::abs(warp.cy - cy) < half))
            return false;
        // Converged when no window corner moves by more than epsilon.
        const double move =
            std::abs(dp[4]) + std::abs(dp[5]) +
            half * (std::abs(dp[0]) + std::abs(dp[1]) + std::abs(dp[2]) + std::abs(dp[3]));
        if (move <= eps) break;
    }
    cx = warp.cx;
    cy = warp.cy;
    return true;
}

}  // namespace am::vision
