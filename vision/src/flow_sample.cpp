// Fixed-point bilinear sampling (conventions in flow_sample.h).
#include "flow_sample.h"

#include <algorithm>
#include <cmath>

namespace am::vision {

namespace {

// One output row: 16-bit arithmetic is exact (weights sum to 256, pixels <= 255).
inline void sampleRow(const uint8_t* __restrict a, const uint8_t* __restrict b, uint16_t w00,
                      uint16_t w01, uint16_t w10, uint16_t w11, int16_t* __restrict out, int n) {
    for (int x = 0; x < n; ++x) {
        const uint16_t s =
            static_cast<uint16_t>(w00 * a[x] + w01 * a[x + 1] + w10 * b[x] + w11 * b[x + 1] + 4);
        out[x] = static_cast<int16_t>(s >> 3);
    }
}

inline int clampi(int v, int lo, int hi) {
    return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace

void sampleGrid(const uint8_t* src, std::ptrdiff_t stride, const BilinearTap& tap, int w, int h,
                int16_t* out, std::ptrdiff_t outStride) {
    for (int y = 0; y < h; ++y)
        sampleRow(src + y * stride, src + (y + 1) * stride, tap.w00, tap.w01, tap.w10, tap.w11,
                  out + y * outStride, w);
}

void copyClamped(GrayView image, int x, int y, int w, int h, uint8_t* out,
                 std::ptrdiff_t outStride) {
    const int cols = image.width(), rows = image.height();
    // Columns [0, left) replicate column 0, [right, w) replicate the last one.
    const int left = std::clamp(-x, 0, w), right = std::clamp(cols - x, left, w);
    for (int r = 0; r < h; ++r) {
        const uint8_t* src = image.row(clampi(y + r, 0, rows - 1));
        uint8_t* dst = out + r * outStride;
        std::fill_n(dst, left, src[0]);
        if (right > left) std::copy_n(src + x + left, right - left, dst + left);
        std::fill_n(dst + right, w - right, src[cols - 1]);
    }
}

namespace {

struct Corners {
    int x0, x1, y0, y1;
};

inline Corners corners(const BilinearTap& t, int cols, int rows) {
    Corners c;
    c.x0 = clampi(t.x, 0, cols - 1);
    c.x1 = clampi(t.x + 1, 0, cols - 1);
    c.y0 = clampi(t.y, 0, rows - 1);
    c.y1 = clampi(t.y + 1, 0, rows - 1);
    return c;
}

template <class T>
inline int interp(const ImageView<const T>& img, const Corners& c, const BilinearTap& t) {
    const T* r0 = img.row(c.y0);
    const T* r1 = img.row(c.y1);
    return t.w00 * r0[c.x0] + t.w01 * r0[c.x1] + t.w10 * r1[c.x0] + t.w11 * r1[c.x1];
}

}  // namespace

namespace {

// Taps are computed a chunk of positions at a time, one array per field, in a loop without
// branches that the compiler vectorises; the gathers that use them come after.
constexpr int kTapChunk = 64;

struct TapChunk {
    alignas(32) int32_t x[kTapChunk], y[kTapChunk];
    alignas(32) int32_t w00[kTapChunk], w01[kTapChunk], w10[kTapChunk], w11[kTapChunk];
};

// In float: p * 256 is exact and p * 256 + 0.5 too while |p| < 2^14 (its ulp is then at most
// 0.5), so these taps are bilinearTap's, bit for bit. Positions beyond that (or NaN) are
// clamped to +-2^14 pixels, outside every image: their taps are flagged and clamped anyway.
inline int32_t fixedFloor(float p) {
    constexpr float kLimit = 16384.0f;
    p = p > -kLimit ? p : -kLimit;  // NaN goes to -kLimit
    p = p < kLimit ? p : kLimit;
    const float v = p * static_cast<float>(kSubpixelOne) + 0.5f;
    const int32_t i = static_cast<int32_t>(v);
    return i - (static_cast<float>(i) > v);
}

void computeTaps(const Vec2f* pts, int n, TapChunk& c) {
    for (int i = 0; i < n; ++i) {
        const int32_t fx = fixedFloor(pts[i].x()), fy = fixedFloor(pts[i].y());
        c.x[i] = fx >> kSubpixelBits;
        c.y[i] = fy >> kSubpixelBits;
        const int32_t ax = fx & (kSubpixelOne - 1), ay = fy & (kSubpixelOne - 1);
        const int32_t bx = kSubpixelOne - ax, by = kSubpixelOne - ay;
        int32_t w00 = (bx * by + 128) >> 8, w01 = (ax * by + 128) >> 8, w10 = (bx * ay + 128) >> 8,
                w11 = (ax * ay + 128) >> 8;
        // bilinearTapFixed's rule: the rounding remainder to the largest, the first of equals.
        const int32_t rest = kSubpixelOne - (w00 + w01 + w10 + w11);
        const int32_t top = std::max(std::max(w00, w01), std::max(w10, w11));
        const int32_t to00 = w00 == top, to01 = !to00 & (w01 == top);
        const int32_t to10 = !to00 & !to01 & (w10 == top), to11 = !to00 & !to01 & !to10;
        c.w00[i] = w00 + to00 * rest;
        c.w01[i] = w01 + to01 * rest;
        c.w10[i] = w10 + to10 * rest;
        c.w11[i] = w11 + to11 * rest;
    }
}

inline BilinearTap tapAt(const TapChunk& c, int i) {
    BilinearTap t;
    t.x = c.x[i];
    t.y = c.y[i];
    t.w00 = static_cast<uint16_t>(c.w00[i]);
    t.w01 = static_cast<uint16_t>(c.w01[i]);
    t.w10 = static_cast<uint16_t>(c.w10[i]);
    t.w11 = static_cast<uint16_t>(c.w11[i]);
    return t;
}

}  // namespace

// Each sampler writes its chunk loop out: through one loop taking a lambda, GCC kept less in
// registers and 4096 samples took 10 % longer (bench_lk sample_ours).
int sampleIntensity(GrayView image, std::span<const Vec2f> pts, std::span<int16_t> outI,
                    std::span<uint8_t> valid) {
    if (image.empty() || outI.size() < pts.size() || valid.size() < pts.size()) return 0;
    const int cols = image.width(), rows = image.height();
    const std::ptrdiff_t stride = image.stride();
    const int n = static_cast<int>(pts.size());
    TapChunk taps;
    int count = 0;
    for (int start = 0; start < n; start += kTapChunk) {
        const int m = std::min(kTapChunk, n - start);
        computeTaps(pts.data() + start, m, taps);
        for (int k = 0; k < m; ++k) {
            const BilinearTap t = tapAt(taps, k);
            const size_t i = static_cast<size_t>(start + k);
            if (t.x >= 0 && t.y >= 0 && t.x + 1 < cols && t.y + 1 < rows) {
                const uint8_t* p = image.row(t.y) + t.x;
                outI[i] = static_cast<int16_t>(
                    (t.w00 * p[0] + t.w01 * p[1] + t.w10 * p[stride] + t.w11 * p[stride + 1] + 4) >>
                    3);
                valid[i] = 1;
                ++count;
                continue;
            }
            const Corners c = corners(t, cols, rows);
            outI[i] = static_cast<int16_t>((interp(image, c, t) + 4) >> 3);
            valid[i] = 0;
        }
    }
    return count;
}

int sampleIntensityGradients(GrayView image, GradView gx, GradView gy, std::span<const Vec2f> pts,
                             std::span<int16_t> outI, std::span<int16_t> outGx,
                             std::span<int16_t> outGy, std::span<uint8_t> valid) {
    const size_t total = pts.size();
    if (image.empty() || gx.width() != image.width() || gx.height() != image.height() ||
        gy.width() != image.width() || gy.height() != image.height() || outI.size() < total ||
        outGx.size() < total || outGy.size() < total || valid.size() < total)
        return 0;
    const int cols = image.width(), rows = image.height();
    const std::ptrdiff_t sI = image.stride(), sX = gx.stride(), sY = gy.stride();
    const int n = static_cast<int>(total);
    TapChunk taps;
    int count = 0;
    for (int start = 0; start < n; start += kTapChunk) {
        const int m = std::min(kTapChunk, n - start);
        computeTaps(pts.data() + start, m, taps);
        for (int k = 0; k < m; ++k) {
            const BilinearTap t = tapAt(taps, k);
            const size_t i = static_cast<size_t>(start + k);
            if (t.x >= 0 && t.y >= 0 && t.x + 1 < cols && t.y + 1 < rows) {
                // Inside: the 2x2 neighbourhood without clamping (the same sums as interp).
                const auto at = [&t](const auto* p, std::ptrdiff_t stride) {
                    return t.w00 * p[0] + t.w01 * p[1] + t.w10 * p[stride] + t.w11 * p[stride + 1];
                };
                outI[i] = static_cast<int16_t>((at(image.row(t.y) + t.x, sI) + 4) >> 3);
                outGx[i] = static_cast<int16_t>((at(gx.row(t.y) + t.x, sX) + 128) >> 8);
                outGy[i] = static_cast<int16_t>((at(gy.row(t.y) + t.x, sY) + 128) >> 8);
                valid[i] = 1;
                ++count;
                continue;
            }
            const Corners c = corners(t, cols, rows);
            outI[i] = static_cast<int16_t>((interp(image, c, t) + 4) >> 3);
            outGx[i] = static_cast<int16_t>((interp(gx, c, t) + 128) >> 8);
            outGy[i] = static_cast<int16_t>((interp(gy, c, t) + 128) >> 8);
            valid[i] = 0;
        }
    }
    return count;
}

bool samplePatch(GrayView image, double x0, double y0, int w, int h, int16_t* out,
                 std::ptrdiff_t outStride) {
    if (image.empty() || w <= 0 || h <= 0) return false;
    const BilinearTap t = bilinearTap(x0, y0);
    const int cols = image.width(), rows = image.height();
    if (t.x + w < 0 || t.y + h < 0 || t.x >= cols || t.y >= rows) return false;
    if (t.x >= 0 && t.y >= 0 && t.x + w < cols && t.y + h < rows) {
        sampleGrid(image.row(t.y) + t.x, image.stride(), t, w, h, out, outStride);
        return true;
    }
    // Border: one clamped source row pair at a time, no allocation.
    for (int y = 0; y < h; ++y) {
        const uint8_t* r0 = image.row(clampi(t.y + y, 0, rows - 1));
        const uint8_t* r1 = image.row(clampi(t.y + y + 1, 0, rows - 1));
        for (int x = 0; x < w; ++x) {
            const int xa = clampi(t.x + x, 0, cols - 1), xb = clampi(t.x + x + 1, 0, cols - 1);
            const int s = t.w00 * r0[xa] + t.w01 * r0[xb] + t.w10 * r1[xa] + t.w11 * r1[xb];
            out[y * outStride + x] = static_cast<int16_t>((s + 4) >> 3);
        }
    }
    return true;
}

}  // namespace am::vision
