// Image pyramid and Scharr gradients: integer, row-wise loops GCC vectorises (uint16 lanes).
#include "pyramid.h"

#include <algorithm>
#include <string>

#include "param_table.h"

namespace am::vision {
namespace {

constexpr ParamRange<PyramidParams> kPyramidRanges[] = {
    {"maxLevel", &PyramidParams::maxLevel, 0, kMaxPyramidLevels - 1},
};

// Reflect-101 index into [0, n) ("gfedcb|abcdefgh|gfedcba"), as OpenCV's default border.
inline int reflect101(int i, int n) {
    if (n == 1) return 0;
    while (i < 0 || i >= n) {
        if (i < 0) i = -i;
        if (i >= n) i = 2 * n - 2 - i;
    }
    return i;
}

// v[x] = r0 + 4 r1 + 6 r2 + 4 r3 + r4 (<= 4080, exact in uint16).
void verticalBinomial(const uint8_t* __restrict r0, const uint8_t* __restrict r1,
                      const uint8_t* __restrict r2, const uint8_t* __restrict r3,
                      const uint8_t* __restrict r4, uint16_t* __restrict v, int n) {
    for (int x = 0; x < n; ++x)
        v[x] = static_cast<uint16_t>(r0[x] + r4[x] + 4 * (r1[x] + r3[x]) + 6 * r2[x]);
}

// out[x] = (v[2x-2] + 4 v[2x-1] + 6 v[2x] + 4 v[2x+1] + v[2x+2] + 128) >> 8 (<= 65408).
void horizontalBinomialDecimate(const uint16_t* __restrict v, uint8_t* __restrict out, int n) {
    for (int x = 0; x < n; ++x) {
        const uint16_t* p = v + 2 * x;
        const uint16_t s =
            static_cast<uint16_t>(p[-2] + p[2] + 4 * (p[-1] + p[1]) + 6 * p[0] + 128);
        out[x] = static_cast<uint8_t>(s >> 8);
    }
}

}  // namespace

void pyrDown(GrayView src, GrayImage& dst, Image<uint16_t>& scratch) {
    const int w = src.width(), h = src.height();
    const int dw = (w + 1) / 2, dh = (h + 1) / 2;
    dst.resize(dw, dh);
    scratch.resize(w + 4, 1);
    uint16_t* v = scratch.row(0) + 2;  // v[-2 .. w+1] valid
    for (int y = 0; y < dh; ++y) {
        const int sy = 2 * y;
        verticalBinomial(src.row(reflect101(sy - 2, h)), src.row(reflect101(sy - 1, h)),
                         src.row(sy), src.row(reflect101(sy + 1, h)),
                         src.row(reflect101(sy + 2, h)), v, w);
        v[-1] = v[reflect101(-1, w)];
        v[-2] = v[reflect101(-2, w)];
        v[w] = v[reflect101(w, w)];
        v[w + 1] = v[reflect101(w + 1, w)];
        horizontalBinomialDecimate(v, dst.row(y), dw);
    }
}

namespace {

// s = 3 r0 + 10 r1 + 3 r2 (<= 4080), d = r2 - r0 (+-255).
void scharrVertical(const uint8_t* __restrict r0, const uint8_t* __restrict r1,
                    const uint8_t* __restrict r2, int16_t* __restrict s, int16_t* __restrict d,
                    int n) {
    for (int x = 0; x < n; ++x) {
        s[x] = static_cast<int16_t>(3 * (r0[x] + r2[x]) + 10 * r1[x]);
        d[x] = static_cast<int16_t>(r2[x] - r0[x]);
    }
}

// gx = s[x+1] - s[x-1], gy = 3 (d[x-1] + d[x+1]) + 10 d[x] (both within +-4080).
void scharrHorizontal(const int16_t* __restrict s, const int16_t* __restrict d,
                      int16_t* __restrict gx, int16_t* __restrict gy, int n) {
    for (int x = 0; x < n; ++x) {
        gx[x] = static_cast<int16_t>(s[x + 1] - s[x - 1]);
        gy[x] = static_cast<int16_t>(3 * (d[x - 1] + d[x + 1]) + 10 * d[x]);
    }
}

}  // namespace

void scharrGradients(GrayView src, GradImage& gx, GradImage& gy, Image<int16_t>& scratch) {
    const int w = src.width(), h = src.height();
    gx.resize(w, h);
    gy.resize(w, h);
    scratch.resize(w + 2, 2);
    int16_t* s = scratch.row(0) + 1;  // s[-1 .. w] valid
    int16_t* d = scratch.row(1) + 1;
    for (int y = 0; y < h; ++y) {
        const uint8_t* r0 = src.row(std::max(y - 1, 0));
        const uint8_t* r2 = src.row(std::min(y + 1, h - 1));
        scharrVertical(r0, src.row(y), r2, s, d, w);
        s[-1] = s[0];
        d[-1] = d[0];
        s[w] = s[w - 1];
        d[w] = d[w - 1];
        scharrHorizontal(s, d, gx.row(y), gy.row(y), w);
    }
}

Status validate(const PyramidParams& params) {
    return checkRanges<PyramidParams>("pyramid", params, kPyramidRanges);
}

Status Pyramid::build(GrayView image, const PyramidParams& params) {
    levels_ = 0;
    hasGradients_ = false;
    if (image.empty()) return fail("pyramid: empty image");
    if (Status st = validate(params); !st) return st;
    GrayImage& base = images_[0];
    base.resize(image.width(), image.height());
    for (int y = 0; y < image.height(); ++y) std::copy_n(image.row(y), image.width(), base.row(y));
    int n = 1;
    while (n <= params.maxLevel) {
        const GrayImage& prev = images_[static_cast<size_t>(n - 1)];
        if ((prev.width() + 1) / 2 < kMinLevelSize || (prev.height() + 1) / 2 < kMinLevelSize)
            break;
        pyrDown(prev.view(), images_[static_cast<size_t>(n)], rows_);
        ++n;
    }
    if (params.gradients) {
        for (int k = 0; k < n; ++k)
            scharrGradients(images_[static_cast<size_t>(k)].view(), gx_[static_cast<size_t>(k)],
                            gy_[static_cast<size_t>(k)], grad_);
        hasGradients_ = true;
    }
    levels_ = n;
    return {};
}

}  // namespace am::vision
