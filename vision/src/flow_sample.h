// Fixed-point bilinear sampling shared by the sparse LK tracker and the cylinder head tracker.
//
// Conventions (every flow function uses them):
// - Positions are quantised to 1/256 pixel (kSubpixelBits = 8), rounding to nearest.
// - Bilinear weights are four uint16 that sum to exactly 256 (each w_ij = round(256 * area),
//   the rounding remainder added to the largest), so 256 * 255 fits in 16 bits and the
//   interpolation of uint8 pixels runs in 16-bit lanes.
// - A sampled intensity is int16 in 1/32 grey level: I32 = round(32 * I) (<= 8160).
// - A gradient is int16 Scharr (pyramid.h): G = 32 * dI/dx, so I32 and G share one scale.
// Pixel centres are at integer coordinates; pixel (x, y) covers [x - 0.5, x + 0.5).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/image.h"
#include "pyramid.h"

namespace am::vision {

using Vec2f = Eigen::Vector2f;

inline constexpr int kSubpixelBits = 8;
inline constexpr int kSubpixelOne = 1 << kSubpixelBits;  // 256
inline constexpr int kIntensityBits = 5;                 // I32 = 32 * grey

struct BilinearTap {
    int x = 0, y = 0;                               // top-left pixel of the 2x2 neighbourhood
    uint16_t w00 = 256, w01 = 0, w10 = 0, w11 = 0;  // (x,y) (x+1,y) (x,y+1) (x+1,y+1)
};

// The tap of a position already in fixed point: (fx, fy) in 1/256 pixel. Inline: the
// samplers call it once a point, in their innermost loop.
inline BilinearTap bilinearTapFixed(int64_t fx, int64_t fy) {
    BilinearTap t;
    t.x = static_cast<int>(fx >> kSubpixelBits);
    t.y = static_cast<int>(fy >> kSubpixelBits);
    const int ax = static_cast<int>(fx & (kSubpixelOne - 1));
    const int ay = static_cast<int>(fy & (kSubpixelOne - 1));
    const int bx = kSubpixelOne - ax, by = kSubpixelOne - ay;
    int w00 = (bx * by + 128) >> 8, w01 = (ax * by + 128) >> 8, w10 = (bx * ay + 128) >> 8,
        w11 = (ax * ay + 128) >> 8;
    // The rounding remainder goes to the largest weight (the first of equals). Without
    // branches: which weight is largest follows the sub-pixel position, which is random.
    const int rest = kSubpixelOne - (w00 + w01 + w10 + w11);
    const int top = std::max(std::max(w00, w01), std::max(w10, w11));
    const bool to00 = w00 == top, to01 = !to00 && w01 == top;
    const bool to10 = !to00 && !to01 && w10 == top, to11 = !to00 && !to01 && !to10;
    w00 += to00 * rest;
    w01 += to01 * rest;
    w10 += to10 * rest;
    w11 += to11 * rest;
    t.w00 = static_cast<uint16_t>(w00);
    t.w01 = static_cast<uint16_t>(w01);
    t.w10 = static_cast<uint16_t>(w10);
    t.w11 = static_cast<uint16_t>(w11);
    return t;
}

// The tap of position (x, y) in pixels (|x|, |y| < 2^22). x * 256 is exact, so a fused
// multiply-add gives the same result: bit-identical on every target.
inline BilinearTap bilinearTap(double x, double y) {
    // floor() without the library call (x86-64 before SSE4.1 has no rounding instruction):
    // truncate, then step down where truncation went up.
    const auto floorToInt = [](double v) {
        const int64_t i = static_cast<int64_t>(v);
        return static_cast<double>(i) > v ? i - 1 : i;
    };
    return bilinearTapFixed(floorToInt(x * kSubpixelOne + 0.5), floorToInt(y * kSubpixelOne + 0.5));
}

// Samples `image` at n positions: outI[i] = I32 at pts[i]. A position whose 2x2 neighbourhood
// is not inside the image is sampled with the border replicated and gets valid[i] = 0 (else 1).
// Returns the number of valid samples. All spans hold at least pts.size() elements; the
// caller owns them (no allocation).
int sampleIntensity(GrayView image, std::span<const Vec2f> pts, std::span<int16_t> outI,
                    std::span<uint8_t> valid);

// As sampleIntensity, plus the bilinearly interpolated gradients (int16 Scharr scale) from
// a pyramid level's gradX / gradY (same size as image).
int sampleIntensityGradients(GrayView image, GradView gx, GradView gy, std::span<const Vec2f> pts,
                             std::span<int16_t> outI, std::span<int16_t> outGx,
                             std::span<int16_t> outGy, std::span<uint8_t> valid);

// Unchecked kernel: samples the w x h grid whose top-left tap is `tap`, reading from `src`,
// which points at pixel (tap.x, tap.y) and must have (w + 1) x (h + 1) readable pixels.
// out[y * outStride + x] = I32. 16-bit lanes; GCC vectorises it.
void sampleGrid(const uint8_t* src, std::ptrdiff_t stride, const BilinearTap& tap, int w, int h,
                int16_t* out, std::ptrdiff_t outStride);

// Copies the w x h block with top-left (x, y) of `image` into `out`, replicating the border
// for the part outside the image (for windows that overlap the image edge).
void copyClamped(GrayView image, int x, int y, int w, int h, uint8_t* out,
                 std::ptrdiff_t outStride);

// Samples the regular w x h grid with top-left at sub-pixel (x0, y0), one pixel apart:
// out[y * outStride + x] = I32 at (x0 + x, y0 + y). The border is replicated outside the
// image. Returns false (and samples nothing) if the grid lies wholly outside the image.
bool samplePatch(GrayView image, double x0, double y0, int w, int h, int16_t* out,
                 std::ptrdiff_t outStride);

}  // namespace am::vision
