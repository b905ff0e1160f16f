// Pyramid, Scharr gradients and fixed-point sampling (vision/src/pyramid.h,
// vision/src/flow_sample.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "flow_sample.h"
#include "pyramid.h"

#ifdef AM_HAVE_OPENCV
#include <opencv2/imgproc.hpp>
#endif

namespace am::vision {
namespace {

GrayImage randomImage(int w, int h, unsigned seed) {
    GrayImage img(w, h);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> d(0, 255);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) img(x, y) = static_cast<uint8_t>(d(rng));
    return img;
}

int reflect101(int i, int n) {
    if (i < 0) i = -i;
    if (i >= n) i = 2 * n - 2 - i;
    return i;
}

// Straightforward 5x5 reference: sum of k[i] k[j] p / 256, rounded half up.
GrayImage referencePyrDown(const GrayImage& src) {
    const int k[5] = {1, 4, 6, 4, 1};
    GrayImage dst((src.width() + 1) / 2, (src.height() + 1) / 2);
    for (int y = 0; y < dst.height(); ++y)
        for (int x = 0; x < dst.width(); ++x) {
            int s = 0;
            for (int j = -2; j <= 2; ++j)
                for (int i = -2; i <= 2; ++i)
                    s += k[j + 2] * k[i + 2] *
                         src(reflect101(2 * x + i, src.width()),
                             reflect101(2 * y + j, src.height()));
            dst(x, y) = static_cast<uint8_t>((s + 128) >> 8);
        }
    return dst;
}

TEST(PyramidTest, LevelSizesAndValidation) {
    const GrayImage img = randomImage(641, 479, 1);
    Pyramid pyr;
    ASSERT_TRUE(pyr.build(img.view(), {.maxLevel = 3}).ok());
    ASSERT_EQ(pyr.levels(), 4);
    const int expectW[4] = {641, 321, 161, 81}, expectH[4] = {479, 240, 120, 60};
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(pyr.level(k).width(), expectW[k]);
        EXPECT_EQ(pyr.level(k).height(), expectH[k]);
    }
    EXPECT_TRUE(pyr.gradX(0).empty());
    // Level 0 is a copy: the source may go away.
    EXPECT_NE(pyr.level(0).data(), img.data());
    EXPECT_EQ(pyr.level(0)(100, 200), img(100, 200));
    // Too small levels are not built.
    const GrayImage small = randomImage(40, 30, 2);
    ASSERT_TRUE(pyr.build(small.view(), {.maxLevel = 5}).ok());
    EXPECT_EQ(pyr.levels(), 3);  // 40x30 -> 20x15 -> 10x8; 5x4 is below kMinLevelSize
    EXPECT_FALSE(pyr.build(img.view(), {.maxLevel = kMaxPyramidLevels}).ok());
    EXPECT_TRUE(pyr.empty());
    EXPECT_FALSE(pyr.build(GrayView{}, {}).ok());
}

TEST(PyramidTest, MatchesReferenceBinomialExactly) {
    for (const auto& [w, h] : {std::pair{37, 23}, std::pair{64, 48}, std::pair{9, 9}}) {
        const GrayImage img = randomImage(w, h, static_cast<unsigned>(w * h));
        GrayImage out;
        Image<uint16_t> scratch;
        pyrDown(img.view(), out, scratch);
        const GrayImage ref = referencePyrDown(img);
        ASSERT_EQ(out.width(), ref.width());
        ASSERT_EQ(out.height(), ref.height());
        int mismatches = 0;
        for (int y = 0; y < ref.height(); ++y)
            for (int x = 0; x < ref.width(); ++x) mismatches += out(x, y) != ref(x, y);
        EXPECT_EQ(mismatches, 0) << w << "x" << h;
    }
}

TEST(PyramidTest, LowPassSuppressesFrequenciesAboveTheNewNyquist) {
    // Period 3 pixels: above level 1's Nyquist (period 4). The binomial kernel passes
    // ((1 + cos(2 pi / 3)) / 2)^2 = 6 % of it; a 2x2 box average would pass 50 %.
    const int w = 96, h = 96;
    GrayImage img(w, h);
    const double amp = 100;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            img(x, y) = static_cast<uint8_t>(std::lround(128 + amp * std::cos(2 * M_PI * x / 3.0)));
    Pyramid pyr;
    ASSERT_TRUE(pyr.build(img.view(), {.maxLevel = 1}).ok());
    const GrayView l1 = pyr.level(1);
    int lo = 255, hi = 0;
    for (int y = 4; y < l1.height() - 4; ++y)
        for (int x = 4; x < l1.width() - 4; ++x) {
            lo = std::min<int>(lo, l1(x, y));
            hi = std::max<int>(hi, l1(x, y));
        }
    EXPECT_LE((hi - lo) / 2.0, 0.1 * amp);
    EXPECT_NEAR((hi + lo) / 2.0, 128, 3);
}

#ifdef AM_HAVE_OPENCV
TEST(PyramidTest, MatchesOpenCVPyrDown) {
    const GrayImage img = randomImage(160, 121, 7);
    cv::Mat src(img.height(), img.width(), CV_8U, const_cast<uint8_t*>(img.data()),
                static_cast<size_t>(img.stride()));
    cv::Mat ref;
    cv::pyrDown(src, ref);
    GrayImage out;
    Image<uint16_t> scratch;
    pyrDown(img.view(), out, scratch);
    ASSERT_EQ(out.width(), ref.cols);
    ASSERT_EQ(out.height(), ref.rows);
    int mismatches = 0;
    for (int y = 0; y < ref.rows; ++y)
        for (int x = 0; x < ref.cols; ++x) mismatches += out(x, y) != ref.at<uint8_t>(y, x);
    EXPECT_EQ(mismatches, 0);
}

TEST(ScharrTest, MatchesOpenCVScharrInside) {
    const GrayImage img = randomImage(50, 40, 9);
    cv::Mat src(img.height(), img.width(), CV_8U, const_cast<uint8_t*>(img.data()),
                static_cast<size_t>(img.stride()));
    cv::Mat rx, ry;
    cv::Scharr(src, rx, CV_16S, 1, 0);
    cv::Scharr(src, ry, CV_16S, 0, 1);
    GradImage gx, gy;
    Image<int16_t> scratch;
    scharrGradients(img.view(), gx, gy, scratch);
    int mismatches = 0;
    for (int y = 1; y < img.height() - 1; ++y)
        for (int x = 1; x < img.width() - 1; ++x)
            mismatches += gx(x, y) != rx.at<int16_t>(y, x) || gy(x, y) != ry.at<int16_t>(y, x);
    EXPECT_EQ(mismatches, 0);
}
#endif

TEST(ScharrTest, RampGivesThirtyTwoTimesTheSlope) {
    GrayImage img(40, 30);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) img(x, y) = static_cast<uint8_t>(20 + 3 * x + 2 * y);
    Pyramid pyr;
    ASSERT_TRUE(pyr.build(img.view(), {.maxLevel = 0, .gradients = true}).ok());
    ASSERT_TRUE(pyr.hasGradients());
    for (int y = 1; y < 29; ++y)
        for (int x = 1; x < 39; ++x) {
            ASSERT_EQ(pyr.gradX(0)(x, y), 32 * 3);
            ASSERT_EQ(pyr.gradY(0)(x, y), 32 * 2);
        }
}

TEST(SampleTest, TapWeightsSumTo256AndFollowThePosition) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> d(-50, 50);
    for (int i = 0; i < 2000; ++i) {
        const double x = d(rng), y = d(rng);
        const BilinearTap t = bilinearTap(x, y);
        ASSERT_EQ(t.w00 + t.w01 + t.w10 + t.w11, 256);
        // The weights' centroid is the position to within the 1/256 quantisation.
        const double cx = t.x + (t.w01 + t.w11) / 256.0, cy = t.y + (t.w10 + t.w11) / 256.0;
        ASSERT_NEAR(cx, x, 1.5 / 256) << x;
        ASSERT_NEAR(cy, y, 1.5 / 256) << y;
    }
}

// Every 1/256 sub-pixel position against the convention of flow_sample.h written out:
// each weight round(256 * area), the remainder added to the largest (the first of equals).
TEST(SampleTest, TapWeightsAreRoundedAreasWithTheRemainderOnTheFirstLargest) {
    for (int ay = 0; ay < 256; ++ay)
        for (int ax = 0; ax < 256; ++ax) {
            const int bx = 256 - ax, by = 256 - ay;
            int w[4] = {(bx * by + 128) >> 8, (ax * by + 128) >> 8, (bx * ay + 128) >> 8,
                        (ax * ay + 128) >> 8};
            *std::max_element(w, w + 4) += 256 - (w[0] + w[1] + w[2] + w[3]);
            const BilinearTap t = bilinearTapFixed(5 * 256 + ax, -3 * 256 + ay);
            ASSERT_EQ(t.x, 5);
            ASSERT_EQ(t.y, -3);
            ASSERT_EQ(t.w00, w[0]) << ax << "," << ay;
            ASSERT_EQ(t.w01, w[1]) << ax << "," << ay;
            ASSERT_EQ(t.w10, w[2]) << ax << "," << ay;
            ASSERT_EQ(t.w11, w[3]) << ax << "," << ay;
        }
    // Rounding to the nearest 1/256 on both sides of zero.
    EXPECT_EQ(bilinearTap(-0.5 / 256, 0).x, 0);
    EXPECT_EQ(bilinearTap(-0.51 / 256, 0).x, -1);
    EXPECT_EQ(bilinearTap(-1.0, 2.999 / 256).w10, 3);
}

TEST(SampleTest, IntensityAndGradientsMatchExactBilinear) {
    const GrayImage img = randomImage(64, 48, 11);
    Pyramid pyr;
    ASSERT_TRUE(pyr.build(img.view(), {.maxLevel = 0, .gradients = true}).ok());
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> dx(1, 62), dy(1, 46);
    std::vector<Vec2f> pts(500);
    for (auto& p : pts) p = Vec2f(dx(rng), dy(rng));
    pts.push_back(Vec2f(-3.f, 10.f));  // outside: flagged
    pts.push_back(Vec2f(63.5f, 10.f));
    std::vector<int16_t> I(pts.size()), gx(pts.size()), gy(pts.size());
    std::vector<uint8_t> valid(pts.size());
    const int n =
        sampleIntensityGradients(pyr.level(0), pyr.gradX(0), pyr.gradY(0), pts, I, gx, gy, valid);
    EXPECT_EQ(n, 500);
    EXPECT_EQ(valid[500], 0);
    EXPECT_EQ(valid[501], 0);
    double worstI = 0, worstG = 0;
    for (size_t i = 0; i < 500; ++i) {
        const double x = pts[i].x(), y = pts[i].y();
        const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
        const double a = x - x0, b = y - y0;
        auto bil = [&](auto&& f) {
            return (1 - a) * (1 - b) * f(x0, y0) + a * (1 - b) * f(x0 + 1, y0) +
                   (1 - a) * b * f(x0, y0 + 1) + a * b * f(x0 + 1, y0 + 1);
        };
        const double refI = bil([&](int u, int v) { return double(img(u, v)); });
        const double refGx = bil([&](int u, int v) { return double(pyr.gradX(0)(u, v)); });
        worstI = std::max(worstI, std::abs(I[i] / 32.0 - refI));
        worstG = std::max(worstG, std::abs(gx[i] - refGx));
    }
    // 1/256-pixel weights: error <= 255 * 2/256 grey levels (observed far less), plus rounding.
    EXPECT_LT(worstI, 1.0);
    EXPECT_GT(worstI, 0.0);  // truly fixed point, not exact doubles
    EXPECT_LT(worstG, 4080 * 2.0 / 256 + 1);

    std::vector<int16_t> I2(pts.size());
    EXPECT_EQ(sampleIntensity(pyr.level(0), pts, I2, valid), 500);
    for (size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(I2[i], I[i]);
}

// The samplers compute their taps a chunk at a time in float (flow_sample.cpp): every
// sample, across chunk boundaries, is the one bilinearTap's double taps give, and a position
// far outside or NaN is a flagged border sample, not a read out of bounds.
TEST(SampleTest, ChunkedTapsAreBilinearTapsBitForBit) {
    const GrayImage img = randomImage(64, 48, 17);
    Pyramid pyr;
    ASSERT_TRUE(pyr.build(img.view(), {.maxLevel = 0, .gradients = true}).ok());
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> dx(-2, 65), dy(-2, 49);
    std::vector<Vec2f> pts(1000);
    for (auto& p : pts) p = Vec2f(dx(rng), dy(rng));
    // Exact 1/512 steps (rounding ties) and the edges of the image.
    for (int k = 0; k < 64; ++k) pts.push_back(Vec2f(10 + k / 512.0f, 47 - k / 512.0f));
    const size_t exact = pts.size();
    pts.push_back(Vec2f(1e9f, 5));
    pts.push_back(Vec2f(-1e9f, -1e9f));
    pts.push_back(Vec2f(std::numeric_limits<float>::quiet_NaN(), 5));
    std::vector<int16_t> I(pts.size()), gx(pts.size()), gy(pts.size()), I2(pts.size());
    std::vector<uint8_t> valid(pts.size()), valid2(pts.size());
    const int n =
        sampleIntensityGradients(pyr.level(0), pyr.gradX(0), pyr.gradY(0), pts, I, gx, gy, valid);
    EXPECT_EQ(sampleIntensity(pyr.level(0), pts, I2, valid2), n);
    int inside = 0;
    for (size_t i = 0; i < exact; ++i) {
        const BilinearTap t = bilinearTap(pts[i].x(), pts[i].y());
        const bool in = t.x >= 0 && t.y >= 0 && t.x + 1 < 64 && t.y + 1 < 48;
        ASSERT_EQ(valid[i], in) << i;
        ASSERT_EQ(valid2[i], in) << i;
        if (!in) continue;
        ++inside;
        const auto at = [&t](auto&& f) {
            return t.w00 * f(t.x, t.y) + t.w01 * f(t.x + 1, t.y) + t.w10 * f(t.x, t.y + 1) +
                   t.w11 * f(t.x + 1, t.y + 1);
        };
        ASSERT_EQ(I[i], (at([&](int u, int v) { return int(img(u, v)); }) + 4) >> 3) << i;
        ASSERT_EQ(I2[i], I[i]) << i;
        ASSERT_EQ(gx[i], (at([&](int u, int v) { return int(pyr.gradX(0)(u, v)); }) + 128) >> 8);
        ASSERT_EQ(gy[i], (at([&](int u, int v) { return int(pyr.gradY(0)(u, v)); }) + 128) >> 8);
    }
    EXPECT_EQ(n, inside);
    EXPECT_GT(inside, 900);
    for (size_t i = exact; i < pts.size(); ++i) {
        EXPECT_EQ(valid[i], 0) << i;
        EXPECT_EQ(valid2[i], 0) << i;
    }
}

TEST(SampleTest, PatchEqualsPointSamplesIncludingTheBorder) {
    const GrayImage img = randomImage(30, 20, 13);
    const int w = 12, h = 9;
    for (const auto& [x0, y0] :
         {std::pair{5.3, 4.7}, std::pair{-2.6, 15.2}, std::pair{24.9, -1.1}}) {
        std::vector<int16_t> patch(w * h);
        ASSERT_TRUE(samplePatch(img.view(), x0, y0, w, h, patch.data(), w));
        std::vector<Vec2f> pts;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) pts.push_back(Vec2f(float(x0 + x), float(y0 + y)));
        std::vector<int16_t> I(pts.size());
        std::vector<uint8_t> valid(pts.size());
        (void)sampleIntensity(img.view(), pts, I, valid);
        int mismatches = 0;
        for (size_t i = 0; i < pts.size(); ++i)
            mismatches += std::abs(I[i] - patch[i]) > 1;  // float rounding of pts
        EXPECT_EQ(mismatches, 0) << x0 << "," << y0;
    }
    std::vector<int16_t> patch(w * h);
    EXPECT_FALSE(samplePatch(img.view(), 100.0, 5.0, w, h, patch.data(), w));
}

}  // namespace
}  // namespace am::vision
