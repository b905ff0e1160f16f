// Sparse pyramidal Lucas-Kanade in fixed point (see lk.h).
//
// Inner loops run in 16-bit lanes (bilinear interpolation of uint8 with weights summing to 256)
// and widen to 32 bits only in multiply-accumulate (pmaddwd / smlal), per window row; rows
// are summed in 64 bits, so no window up to 63 pixels wide can overflow:
// |J - I| <= 8160, |g| <= 4080, 64 * 8160 * 4080 < 2^31.
// The window width is padded to a multiple of 8 with zero gradients, so the padding columns
// add nothing to G or b and the vector loops need no scalar tail; each padded width (8 .. 64)
// has its own compiled kernels (templates, picked once per call from a table).
// Vectorisation: plain loops that GCC vectorises, plus GCC's generic 8 x 16-bit vectors where
// its loop vectoriser would leave a scalar tail; no intrinsics, so x86-64 (SSE2) and aarch64
// (NEON) run the same integer operations and give the same results. The only floating point
// is the 2x2 solve per iteration, written so that no contraction into FMA can change it.
#include "lk.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>

#include "param_table.h"

namespace am::vision {
namespace {

using i128 = __int128;

inline int roundUp8(int n) {
    return (n + 7) & ~7;
}

// (a * k) >> 16 in 16-bit lanes (pmulhw; on aarch64 smull + shrn).
inline int16_t mulhi(int16_t a, int16_t k) {
    return static_cast<int16_t>((static_cast<int32_t>(a) * k) >> 16);
}

// 8 lanes of 16 bits in GCC's generic vector extension (no intrinsics).
// GCC's x86-64 loop vectoriser leaves the last 8 of 24, 40 or 56 uint8 lanes scalar; its
// aarch64 one vectorises them itself (8-byte vectors) and turns these 8-byte loads into lane
// extractions. So x86 uses the 8-lane blocks below for widths that are not a multiple of 16,
// aarch64 (and anything else) the plain loops. Both are exact integer arithmetic: the same
// results (checked: identical output hashes on x86-64 and on aarch64 under qemu).
#if defined(__x86_64__) || defined(__i386__)
constexpr bool kEightLaneBlocks = true;
#else
constexpr bool kEightLaneBlocks = false;
#endif

using U8x8 = uint8_t __attribute__((vector_size(8)));
using U16x8 = uint16_t __attribute__((vector_size(16)));
using I16x8 = int16_t __attribute__((vector_size(16)));

inline U16x8 load8(const uint8_t* p) {
    U8x8 v;
    std::memcpy(&v, p, sizeof v);
    return __builtin_convertvector(v, U16x8);
}

struct Weights8 {
    U16x8 w00, w01, w10, w11;
    explicit Weights8(const BilinearTap& t)
        : w00(U16x8{} + t.w00), w01(U16x8{} + t.w01), w10(U16x8{} + t.w10), w11(U16x8{} + t.w11) {}
};

// I32 at 8 consecutive grid points (16-bit arithmetic is exact: weights sum to 256).
inline I16x8 bilinear8(const uint8_t* a, const uint8_t* b, const Weights8& w) {
    const U16x8 s =
        load8(a) * w.w00 + load8(a + 1) * w.w01 + load8(b) * w.w10 + load8(b + 1) * w.w11 + 4;
    return reinterpret_cast<I16x8>(s >> 3);
}

// Bilinear samples of a TS-wide grid (TS a multiple of 8), as sampleGrid() in flow_sample.cpp.
template <int TS>
void sampleGridT(const uint8_t* src, std::ptrdiff_t stride, const BilinearTap& t, int h,
                 int16_t* out, std::ptrdiff_t outStride) {
    if constexpr (TS % 16 == 0 || !kEightLaneBlocks) {  // GCC's own loop is best here
        const uint16_t w00 = t.w00, w01 = t.w01, w10 = t.w10, w11 = t.w11;
        for (int y = 0; y < h; ++y) {
            const uint8_t* __restrict a = src + y * stride;
            const uint8_t* __restrict b = a + stride;
            int16_t* __restrict o = out + y * outStride;
            for (int x = 0; x < TS; ++x) {
                const uint16_t v = static_cast<uint16_t>(w00 * a[x] + w01 * a[x + 1] + w10 * b[x] +
                                                         w11 * b[x + 1] + 4);
                o[x] = static_cast<int16_t>(v >> 3);
            }
        }
    } else {
        const Weights8 w(t);
        for (int y = 0; y < h; ++y) {
            const uint8_t* a = src + y * stride;
            const uint8_t* b = a + stride;
            int16_t* o = out + y * outStride;
            for (int x = 0; x < TS; x += 8) {
                const I16x8 v = bilinear8(a + x, b + x, w);
                std::memcpy(o + x, &v, sizeof v);
            }
        }
    }
}

// Template window: from the (h + 2) x (w + 2) samples (1-pixel ring, row stride tw >= WP + 2),
// the window intensities and Scharr gradients back at the 32 * dI/dx scale: with A = the two
// outer differences (|A| <= 16320) and B = the centre one, g = floor(3A / 32) + floor(10B / 32),
// all in 16-bit lanes (pmulhw / sqdmulh). The padding columns [w, WP) are then zeroed.
template <int WP>
void prepareTemplateT(const int16_t* __restrict tmpl, int tw, int w, int h,
                      int16_t* __restrict ival, int16_t* __restrict gx, int16_t* __restrict gy) {
    for (int y = 0; y < h; ++y) {
        const int16_t* __restrict r0 = tmpl + y * tw;
        const int16_t* __restrict r1 = r0 + tw;
        const int16_t* __restrict r2 = r1 + tw;
        int16_t* __restrict iv = ival + y * WP;
        int16_t* __restrict ox = gx + y * WP;
        int16_t* __restrict oy = gy + y * WP;
        for (int x = 0; x < WP; ++x) {
            iv[x] = r1[x + 1];
            const int16_t a = static_cast<int16_t>((r0[x + 2] - r0[x]) + (r2[x + 2] - r2[x]));
            const int16_t b = static_cast<int16_t>(r1[x + 2] - r1[x]);
            const int16_t c = static_cast<int16_t>((r2[x] - r0[x]) + (r2[x + 2] - r0[x + 2]));
            const int16_t d = static_cast<int16_t>(r2[x + 1] - r0[x + 1]);
            ox[x] = static_cast<int16_t>(mulhi(a, 6144) + mulhi(b, 20480));
            oy[x] = static_cast<int16_t>(mulhi(c, 6144) + mulhi(d, 20480));
        }
        for (int x = w; x < WP; ++x) iv[x] = ox[x] = oy[x] = 0;
    }
}

struct Hessian {
    int64_t a11 = 0, a12 = 0, a22 = 0;
};

template <int WP>
Hessian accumulateHessianT(const int16_t* __restrict gx, const int16_t* __restrict gy, int h) {
    Hessian g;
    for (int y = 0; y < h; ++y) {
        const int16_t* __restrict ax = gx + y * WP;
        const int16_t* __restrict ay = gy + y * WP;
        int32_t s11 = 0, s12 = 0, s22 = 0;
        for (int x = 0; x < WP; ++x) {
            s11 += ax[x] * ax[x];
            s12 += ax[x] * ay[x];
            s22 += ay[x] * ay[x];
        }
        g.a11 += s11;
        g.a12 += s12;
        g.a22 += s22;
    }
    return g;
}

// One Gauss-Newton right-hand side: samples the next frame on the window grid (src points at
// the tap's pixel, (WP + 1) x (h + 1) readable) and accumulates b = sum (J - I) [gx gy].
// WP is a compile-time multiple of 8: the differences are formed 8 lanes at a time, then the
// widening multiply-accumulate runs over int16 (pmaddwd / smlal) with no tail.
template <int WP>
void accumulateMismatchT(const uint8_t* src, std::ptrdiff_t stride, const BilinearTap& t,
                         const int16_t* ival, const int16_t* gx, const int16_t* gy, int h,
                         int64_t& b1, int64_t& b2) {
    int64_t sum1 = 0, sum2 = 0;
    if constexpr (WP % 16 == 0 || !kEightLaneBlocks) {  // GCC's own loop is best here
        const uint16_t w00 = t.w00, w01 = t.w01, w10 = t.w10, w11 = t.w11;
        for (int y = 0; y < h; ++y) {
            const uint8_t* __restrict a = src + y * stride;
            const uint8_t* __restrict b = a + stride;
            const int16_t* __restrict iv = ival + y * WP;
            const int16_t* __restrict ax = gx + y * WP;
            const int16_t* __restrict ay = gy + y * WP;
            int32_t s1 = 0, s2 = 0;
            for (int x = 0; x < WP; ++x) {
                const uint16_t v = static_cast<uint16_t>(w00 * a[x] + w01 * a[x + 1] + w10 * b[x] +
                                                         w11 * b[x + 1] + 4);
                const int16_t d = static_cast<int16_t>((v >> 3) - iv[x]);
                s1 += d * ax[x];
                s2 += d * ay[x];
            }
            sum1 += s1;
            sum2 += s2;
        }
        b1 = sum1;
        b2 = sum2;
        return;
    }
    const Weights8 w(t);
    alignas(16) int16_t diff[WP];
    for (int y = 0; y < h; ++y) {
        const uint8_t* a = src + y * stride;
        const uint8_t* b = a + stride;
        const int16_t* iv = ival + y * WP;
        for (int x = 0; x < WP; x += 8) {
            I16x8 tv;
            std::memcpy(&tv, iv + x, sizeof tv);
            const I16x8 d = bilinear8(a + x, b + x, w) - tv;
            std::memcpy(diff + x, &d, sizeof d);
        }
        const int16_t* __restrict ax = gx + y * WP;
        const int16_t* __restrict ay = gy + y * WP;
        int32_t s1 = 0, s2 = 0;
        for (int x = 0; x < WP; ++x) {
            s1 += diff[x] * ax[x];
            s2 += diff[x] * ay[x];
        }
        sum1 += s1;
        sum2 += s2;
    }
    b1 = sum1;
    b2 = sum2;
}

using HessianFn = Hessian (*)(const int16_t*, const int16_t*, int);
using MismatchFn = void (*)(const uint8_t*, std::ptrdiff_t, const BilinearTap&, const int16_t*,
                            const int16_t*, const int16_t*, int, int64_t&, int64_t&);

template <int... K>
constexpr std::array<HessianFn, sizeof...(K)> hessianTable(std::integer_sequence<int, K...>) {
    return {&accumulateHessianT<8 * (K + 1)>...};
}
template <int... K>
constexpr std::array<MismatchFn, sizeof...(K)> mismatchTable(std::integer_sequence<int, K...>) {
    return {&accumulateMismatchT<8 * (K + 1)>...};
}
using SampleFn = void (*)(const uint8_t*, std::ptrdiff_t, const BilinearTap&, int, int16_t*,
                          std::ptrdiff_t);
using PrepareFn = void (*)(const int16_t*, int, int, int, int16_t*, int16_t*, int16_t*);
template <int... K>
constexpr std::array<SampleFn, sizeof...(K)> sampleTable(std::integer_sequence<int, K...>) {
    return {&sampleGridT<8 * (K + 1)>...};
}
template <int... K>
constexpr std::array<PrepareFn, sizeof...(K)> prepareTable(std::integer_sequence<int, K...>) {
    return {&prepareTemplateT<8 * (K + 1)>...};
}
// Index n / 8 - 1 for n = 8 .. 64 (template samples: 8 .. 72).
constexpr auto kSample = sampleTable(std::make_integer_sequence<int, 9>{});
constexpr auto kPrepare = prepareTable(std::make_integer_sequence<int, 8>{});
constexpr auto kHessian = hessianTable(std::make_integer_sequence<int, 8>{});
constexpr auto kMismatch = mismatchTable(std::make_integer_sequence<int, 8>{});

// Sum of |J - I| over the real window columns.
int64_t absoluteResidual(const int16_t* __restrict jval, const int16_t* __restrict ival, int w,
                         int wp, int h) {
    int64_t total = 0;
    for (int y = 0; y < h; ++y) {
        int32_t s = 0;
        const int16_t* __restrict j = jval + y * wp;
        const int16_t* __restrict i = ival + y * wp;
        for (int x = 0; x < w; ++x) s += std::abs(j[x] - i[x]);
        total += s;
    }
    return total;
}

// Fixed-point scales: intensities are 32 I (kIntensityBits), so gradients are 32 dI/dx and G
// holds 32^2 times the (grey / pixel)^2 sums; steps are compared in 1/65536 pixel.
constexpr double kIntensityScale = 1 << kIntensityBits;
constexpr double kGradientScale2 = kIntensityScale * kIntensityScale;
constexpr double kStepScale = 65536.0;
// Two successive steps that cancel to within this (px) are an oscillation between two
// positions, not progress.
constexpr double kOscillationPx = 0.01;

// Step length test without floating-point contraction: |d|^2 <= eps^2 in 1/65536 pixel units.
inline bool shortStep(double dx, double dy, int64_t eps2) {
    if (!(std::abs(dx) < 16384.0 && std::abs(dy) < 16384.0))
        return false;  // also NaN; keeps the casts defined
    const int64_t qx = static_cast<int64_t>(dx * kStepScale),
                  qy = static_cast<int64_t>(dy * kStepScale);
    return qx * qx + qy * qy <= eps2;
}

// Coordinates beyond this are off any image (and keep the fixed-point conversions defined).
inline bool sane(double x, double y) {
    return std::abs(x) < 1e6 && std::abs(y) < 1e6;
}

// The ranges of LkParams (lk.h).
constexpr ParamRange<LkParams> kLkRanges[] = {
    {"windowSize", &LkParams::windowSize, 5, 63},
    {"maxLevel", &LkParams::maxLevel, 0, kMaxPyramidLevels - 1},
    {"maxIterations", &LkParams::maxIterations, 1, 100},
    {"epsilon", &LkParams::epsilon, 0.001, 0.5},
    {"minEigen", &LkParams::minEigen, 0, 1000},
    {"fbThreshold", &LkParams::fbThreshold, 0.05, 5},
    {"maxResidual", &LkParams::maxResidual, 0, 255},
};

}  // namespace

Status validate(const LkParams& params) {
    return checkRanges<LkParams>("lk", params, kLkRanges);
}

const char* toString(LkStatus status) {
    switch (status) {
        case LkStatus::Ok:
            return "ok";
        case LkStatus::OutOfImage:
            return "out-of-image";
        case LkStatus::Untextured:
            return "untextured";
        case LkStatus::FailedBackward:
            return "failed-backward";
        case LkStatus::LargeResidual:
            return "large-residual";
    }
    return "?";
}

LkTracker::LkTracker(const LkParams& params) {
    if (!setParams(params).ok()) (void)setParams(LkParams{});
}

Status LkTracker::setParams(const LkParams& p) {
    if (Status st = validate(p); !st) return st;
    params_ = p;
    const int w = p.windowSize, h = p.windowSize;
    wp_ = roundUp8(w);
    ts_ = roundUp8(w + 2);
    tw_ = wp_ + 8;
    tmpl_.assign(static_cast<size_t>((h + 2) * tw_), 0);
    ival_.assign(static_cast<size_t>(h * wp_), 0);
    gx_.assign(ival_.size(), 0);
    gy_.assign(ival_.size(), 0);
    jval_.assign(ival_.size(), 0);
    patch_.assign(static_cast<size_t>((h + 3) * (tw_ + 1)), 0);  // tw_ + 1 >= ts_ + 1, wp_ + 1
    return {};
}

namespace {

// One level's template window and the kernels for its padded width.
struct Window {
    int w, h, wp;         // window side and padded width
    const int16_t* ival;  // h x wp template intensities
    const int16_t* gx;    // h x wp gradients
    const int16_t* gy;
    uint8_t* patch;  // border patch scratch
    std::ptrdiff_t patchStride;
    MismatchFn mismatch;
};

enum class Iteration : uint8_t {
    Done,       // converged, oscillating or out of iterations: the estimate stands
    LeftImage,  // the window left the level: the estimate so far stands
    NotANumber  // the estimate is off any image: this level's start stands
};

// Gauss-Newton at one level: moves the window's top-left (ox, oy) in the next frame until the
// step is shorter than the tolerance (eps2, squared, in 1/65536 px).
Iteration gaussNewton(GrayView nxt, const Window& win, const Hessian& g, int maxIterations,
                      int64_t eps2, double& ox, double& oy) {
    const int cols = nxt.width(), rows = nxt.height(), w = win.w, h = win.h, wp = win.wp;
    const double invDet = 1.0 / static_cast<double>(static_cast<i128>(g.a11) * g.a22 -
                                                    static_cast<i128>(g.a12) * g.a12);
    double pdx = 0, pdy = 0;
    for (int it = 0; it < maxIterations; ++it) {
        if (!sane(ox, oy)) return Iteration::NotANumber;
        const BilinearTap t = bilinearTap(ox, oy);
        if (t.x < -w || t.y < -h || t.x >= cols || t.y >= rows) return Iteration::LeftImage;
        int64_t b1, b2;
        if (t.x >= 0 && t.y >= 0 && t.x + wp < cols && t.y + h < rows) {
            win.mismatch(nxt.row(t.y) + t.x, nxt.stride(), t, win.ival, win.gx, win.gy, h, b1, b2);
        } else {
            copyClamped(nxt, t.x, t.y, wp + 1, h + 1, win.patch, win.patchStride);
            win.mismatch(win.patch, win.patchStride, t, win.ival, win.gx, win.gy, h, b1, b2);
        }
        // Exact integer numerators, one rounding each: identical on every target.
        const double dx =
            static_cast<double>(static_cast<i128>(g.a12) * b2 - static_cast<i128>(g.a22) * b1) *
            invDet;
        const double dy =
            static_cast<double>(static_cast<i128>(g.a12) * b1 - static_cast<i128>(g.a11) * b2) *
            invDet;
        ox += dx;
        oy += dy;
        if (shortStep(dx, dy, eps2)) break;
        if (it > 0 && std::abs(dx + pdx) < kOscillationPx && std::abs(dy + pdy) < kOscillationPx) {
            ox -= dx * 0.5;  // oscillating between two positions: take the middle
            oy -= dy * 0.5;
            break;
        }
        pdx = dx;
        pdy = dy;
    }
    return Iteration::Done;
}

// The smaller eigenvalue of G per window pixel, in (grey levels / pixel)^2, or -1 when G is
// singular.
double minEigenPerPixel(const Hessian& g, int w, int h) {
    const i128 det = static_cast<i128>(g.a11) * g.a22 - static_cast<i128>(g.a12) * g.a12;
    if (det <= 0) return -1;
    const i128 diff = g.a11 - g.a22;
    const i128 disc = diff * diff + 4 * static_cast<i128>(g.a12) * g.a12;
    // Gradients are 32 dI/dx (kIntensityBits) and the eigenvalue of the 2x2 is half the
    // trace minus half the root: 1 / (2 * 32^2) per pixel.
    const double minEigScale = 1.0 / (2.0 * w * h * kGradientScale2);
    return (static_cast<double>(g.a11 + g.a22) - std::sqrt(static_cast<double>(disc))) *
           minEigScale;
}

}  // namespace

void LkTracker::sampleWindow(GrayView img, const BilinearTap& tt) {
    const int w = params_.windowSize, h = params_.windowSize, wp = wp_, tw = tw_, ts = ts_;
    const int cols = img.width(), rows = img.height();
    const std::ptrdiff_t patchStride = tw + 1;
    const SampleFn sampleTemplate = kSample[static_cast<size_t>(ts / 8 - 1)];
    const PrepareFn prepare = kPrepare[static_cast<size_t>(wp / 8 - 1)];
    const bool inside = tt.x >= 0 && tt.y >= 0 && tt.x + ts < cols && tt.y + h + 2 < rows;
    if (inside) {
        sampleTemplate(img.row(tt.y) + tt.x, img.stride(), tt, h + 2, tmpl_.data(), tw);
    } else {
        copyClamped(img, tt.x, tt.y, ts + 1, h + 3, patch_.data(), patchStride);
        sampleTemplate(patch_.data(), patchStride, tt, h + 2, tmpl_.data(), tw);
    }
    prepare(tmpl_.data(), tw, w, h, ival_.data(), gx_.data(), gy_.data());
    if (inside) return;
    // Window pixels outside the previous frame take no part (zero gradient), as in
    // OpenCV, instead of matching the replicated border.
    const int c0 = std::clamp(-(tt.x + 1), 0, w), c1 = std::clamp(cols - (tt.x + 1), c0, w);
    const int r0 = std::clamp(-(tt.y + 1), 0, h), r1 = std::clamp(rows - (tt.y + 1), r0, h);
    for (int y = 0; y < h; ++y) {
        int16_t* ox = gx_.data() + y * wp;
        int16_t* oy = gy_.data() + y * wp;
        if (y < r0 || y >= r1) {
            std::fill_n(ox, w, int16_t{0});
            std::fill_n(oy, w, int16_t{0});
            continue;
        }
        std::fill_n(ox, c0, int16_t{0});
        std::fill_n(oy, c0, int16_t{0});
        std::fill_n(ox + c1, w - c1, int16_t{0});
        std::fill_n(oy + c1, w - c1, int16_t{0});
    }
}

float LkTracker::windowResidual(GrayView base, double qx, double qy) {
    const int w = params_.windowSize, h = params_.windowSize, wp = wp_;
    const double half = (w - 1) * 0.5;
    const std::ptrdiff_t patchStride = tw_ + 1;
    const BilinearTap t = bilinearTap(qx - half, qy - half);
    if (t.x >= 0 && t.y >= 0 && t.x + wp < base.width() && t.y + h < base.height()) {
        sampleGrid(base.row(t.y) + t.x, base.stride(), t, wp, h, jval_.data(), wp);
    } else {
        copyClamped(base, t.x, t.y, wp + 1, h + 1, patch_.data(), patchStride);
        sampleGrid(patch_.data(), patchStride, t, wp, h, jval_.data(), wp);
    }
    return static_cast<float>(
        static_cast<double>(absoluteResidual(jval_.data(), ival_.data(), w, wp, h)) /
        (kIntensityScale * w * h));
}

LkStatus LkTracker::trackPoint(const Pyramid& prev, const Pyramid& next, int topLevel, Vec2f p,
                               Vec2f& q, bool guess, float* residual) {
    const int w = params_.windowSize, h = params_.windowSize, wp = wp_;
    const double half = (w - 1) * 0.5;
    const int64_t epsQ = static_cast<int64_t>(params_.epsilon * kStepScale);
    const int64_t eps2 = epsQ * epsQ;
    const HessianFn hessian = kHessian[static_cast<size_t>(wp / 8 - 1)];
    const Window win{w,
                     h,
                     wp,
                     ival_.data(),
                     gx_.data(),
                     gy_.data(),
                     patch_.data(),
                     tw_ + 1,
                     kMismatch[static_cast<size_t>(wp / 8 - 1)]};

    const double top = std::ldexp(1.0, -topLevel);
    double qx = guess ? q.x() * top : p.x() * top;
    double qy = guess ? q.y() * top : p.y() * top;

    // On failure q is the estimate so far at level 0's scale (as OpenCV leaves it).
    int level = topLevel;
    auto finish = [&](LkStatus s) {
        const double up = std::ldexp(1.0, level);
        q = Vec2f(static_cast<float>(qx * up), static_cast<float>(qy * up));
        return s;
    };
    if (!sane(p.x(), p.y()) || !sane(qx, qy)) return finish(LkStatus::OutOfImage);
    for (; level >= 0; --level) {
        if (level != topLevel) {
            qx *= 2;
            qy *= 2;
        }
        const double scale = std::ldexp(1.0, -level);
        const GrayView img = prev.level(level);
        const int cols = img.width(), rows = img.height();

        // Template with its 1-pixel ring, top-left at p - half - 1.
        const BilinearTap tt = bilinearTap(p.x() * scale - half - 1.0, p.y() * scale - half - 1.0);
        if (tt.x < -w - 2 || tt.y < -h - 2 || tt.x >= cols || tt.y >= rows) {
            if (level == 0) return finish(LkStatus::OutOfImage);
            continue;
        }
        sampleWindow(img, tt);
        const Hessian g = hessian(gx_.data(), gy_.data(), h);
        const double minEig = minEigenPerPixel(g, w, h);
        if (minEig < 0 || minEig < params_.minEigen) {
            if (level == 0) return finish(LkStatus::Untextured);
            continue;
        }

        double ox = qx - half, oy = qy - half;  // window top-left in the next frame
        const Iteration it =
            gaussNewton(next.level(level), win, g, params_.maxIterations, eps2, ox, oy);
        if (it == Iteration::NotANumber) return finish(LkStatus::OutOfImage);  // q: level's start
        if (it == Iteration::LeftImage && level == 0) return finish(LkStatus::OutOfImage);
        qx = ox + half;
        qy = oy + half;
    }

    level = 0;
    if (params_.affine) (void)refineAffine(next.level(0), qx, qy);
    q = Vec2f(static_cast<float>(qx), static_cast<float>(qy));
    const GrayView base = next.level(0);
    if (!(qx >= 0 && qy >= 0 && qx <= base.width() - 1 && qy <= base.height() - 1))
        return LkStatus::OutOfImage;

    if (residual || params_.maxResidual > 0.f) {
        const float r = windowResidual(base, qx, qy);
        if (residual) *residual = r;
        if (params_.maxResidual > 0.f && r > params_.maxResidual) return LkStatus::LargeResidual;
    }
    return LkStatus::Ok;
}

Status LkTracker::track(const Pyramid& prev, const Pyramid& next, std::span<const Vec2f> prevPts,
                        std::span<Vec2f> nextPts, std::span<LkStatus> status,
                        std::span<float> residual, bool useInitialGuess) {
    const size_t n = prevPts.size();
    if (prev.empty() || next.empty()) return fail("lk: empty pyramid");
    if (prev.level(0).width() != next.level(0).width() ||
        prev.level(0).height() != next.level(0).height())
        return fail("lk: the two pyramids differ in size");
    if (nextPts.size() != n || status.size() != n || (!residual.empty() && residual.size() != n))
        return fail("lk: point, status and residual spans differ in size");
    const int top = std::min({params_.maxLevel, prev.levels() - 1, next.levels() - 1});
    for (size_t i = 0; i < n; ++i) {
        float r = 0;
        status[i] = trackPoint(prev, next, top, prevPts[i], nextPts[i], useInitialGuess,
                               residual.empty() ? nullptr : &r);
        if (!residual.empty()) residual[i] = r;
    }
    if (params_.forwardBackward) {
        if (back_.size() < n) {
            back_.resize(n);
            backStatus_.resize(n);
        }
        // The residual of the forward pass is kept; the backward pass only decides status.
        const double thr = params_.fbThreshold;
        const int64_t thrQ = static_cast<int64_t>(thr * kStepScale);
        for (size_t i = 0; i < n; ++i) {
            if (status[i] != LkStatus::Ok) continue;
            const LkStatus s = trackPoint(next, prev, top, nextPts[i], back_[i], false, nullptr);
            if (s != LkStatus::Ok ||
                !shortStep(static_cast<double>(back_[i].x()) - prevPts[i].x(),
                           static_cast<double>(back_[i].y()) - prevPts[i].y(), thrQ * thrQ))
                status[i] = LkStatus::FailedBackward;
        }
    }
    return {};
}

}  // namespace am::vision
