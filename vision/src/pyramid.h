// Image pyramid: built once per frame, shared by every consumer (sparse LK, head tracker).
//
// Level 0 is a copy of the input (so the camera buffer may go back to the camera right after
// build()), level k+1 is level k low-pass filtered with the 5x5 binomial kernel
// [1 4 6 4 1]^T [1 4 6 4 1] / 256 and decimated by 2 (as OpenCV's pyrDown: size
// ((w + 1) / 2, (h + 1) / 2), border reflected without repeating the edge pixel). A pixel
// (x, y) of level k sits at (x * 2^k, y * 2^k) of level 0.
//
// Optionally each level carries int16 Scharr gradients (3 10 3 smoothing, central difference,
// not normalised: gx = 32 * dI/dx in grey levels per pixel, |gx| <= 4080), the fixed-point
// convention of flow_sample.h. The sparse LK tracker does not need them (it differentiates its
// interpolated window, which is the same thing: interpolation and convolution commute); the
// cylinder head tracker samples them at its template pixels.
//
// Memory: build() allocates on the first frame and whenever the size grows, never for a
// frame of the same size.
#pragma once

#include <array>
#include <cstdint>

#include "core/image.h"
#include "core/result.h"

namespace am::vision {

using GradView = ImageView<const int16_t>;
using GradImage = Image<int16_t>;

struct PyramidParams {
    // Index of the coarsest level (OpenCV's maxLevel): levels() == maxLevel + 1 unless the
    // image is too small (a level narrower or lower than kMinLevelSize is not built).
    // Default 3, range 0..kMaxPyramidLevels-1.
    int maxLevel = 3;
    // Compute Scharr gradients for every level. Default false (sparse LK does not need
    // them); the head tracker turns it on.
    bool gradients = false;
};

inline constexpr int kMaxPyramidLevels = 8;
inline constexpr int kMinLevelSize = 8;

// Fails naming the field outside its range ("pyramid: maxLevel 9 outside 0..7").
Status validate(const PyramidParams& params);

class Pyramid {
public:
    // Builds all levels from `image` (not retained). Fails on an empty image or a bad
    // maxLevel; the pyramid is then empty.
    Status build(GrayView image, const PyramidParams& params = {});

    int levels() const { return levels_; }
    bool empty() const { return levels_ == 0; }
    bool hasGradients() const { return hasGradients_; }
    GrayView level(int k) const { return images_[static_cast<size_t>(k)].view(); }
    // Scharr gradients of level k (empty views without PyramidParams::gradients).
    GradView gradX(int k) const {
        return hasGradients_ ? gx_[static_cast<size_t>(k)].view() : GradView{};
    }
    GradView gradY(int k) const {
        return hasGradients_ ? gy_[static_cast<size_t>(k)].view() : GradView{};
    }

private:
    std::array<GrayImage, kMaxPyramidLevels> images_;
    std::array<GradImage, kMaxPyramidLevels> gx_;
    std::array<GradImage, kMaxPyramidLevels> gy_;
    Image<uint16_t> rows_;  // scratch: vertical filter sums for one output row
    Image<int16_t> grad_;   // scratch: three rows of vertical sums / differences
    int levels_ = 0;
    bool hasGradients_ = false;
};

// One pyramid step: dst = pyrDown(src), dst resized to ((w + 1) / 2, (h + 1) / 2).
// `scratch` is reused between calls (no allocation once large enough).
void pyrDown(GrayView src, GrayImage& dst, Image<uint16_t>& scratch);

// Scharr gradients of `src` (border replicated), gx and gy resized to src's size.
// `scratch` is reused between calls.
void scharrGradients(GrayView src, GradImage& gx, GradImage& gy, Image<int16_t>& scratch);

}  // namespace am::vision
