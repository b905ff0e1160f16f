// HT skin model: the hue / tint conversion against values computed by hand, the table, the
// trainer and the probability map.
#include <gtest/gtest.h>

#include <cmath>

#include "vision/face_detector.h"
#include "vision/skin.h"

namespace am::vision {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets";

// BT.601 limited range, unrounded, as the hand computation uses it.
void toYuv(double r, double g, double b, double& y, double& u, double& v) {
    y = 16 + 0.257 * r + 0.504 * g + 0.098 * b;
    u = 128 - 0.148 * r - 0.291 * g + 0.439 * b;
    v = 128 + 0.439 * r - 0.368 * g - 0.071 * b;
}

// Hand values: H = atan2(sqrt(3) (G - B), 2R - G - B) in degrees; T = atan(r'/g') / 2pi
// + 1/4 (g' > 0) or + 3/4 (g' < 0), with r' ~ 2R - G - B and g' ~ 2G - R - B.
struct Case {
    double r, g, b, hue, tint;
};
// clang-format off
const Case kCases[] = {
    {255, 0, 0, 0.0, 0.5737918},          // red: r' = 2/3, g' = -1/3: atan(-2)/2pi + 3/4
    {0, 255, 0, 120.0, 0.1762082},        // green: atan(-1/2)/2pi + 1/4
    {0, 0, 255, 240.0, 0.875},            // blue: atan(1)/2pi + 3/4
    {255, 255, 0, 60.0, 0.375},           // yellow: r' = g' = 1/6: atan(1)/2pi + 1/4
    {200, 150, 120, 21.7867893, 0.5242949},  // a skin tone: atan2(30 sqrt 3, 130); atan(-6.5)/2pi + 3/4
};
// clang-format on

TEST(Skin, HueTintFromRgbMatchesHandValues) {
    for (const Case& c : kCases) {
        const HueTint ht = hueTintFromRgb(static_cast<float>(c.r), static_cast<float>(c.g),
                                          static_cast<float>(c.b));
        EXPECT_NEAR(ht.hue, c.hue, 1e-3) << c.r << "," << c.g << "," << c.b;
        EXPECT_NEAR(ht.tint, c.tint, 1e-5) << c.r << "," << c.g << "," << c.b;
    }
    // Grey has neither.
    const HueTint grey = hueTintFromRgb(90, 90, 90);
    EXPECT_EQ(grey.hue, 0.0f);
    EXPECT_EQ(grey.tint, 0.0f);
    // Only channel differences matter: scaling and offsets keep H and T.
    const HueTint a = hueTintFromRgb(200, 150, 120), b = hueTintFromRgb(100, 75, 60),
                  c = hueTintFromRgb(230, 180, 150);
    EXPECT_NEAR(a.hue, b.hue, 1e-3);
    EXPECT_NEAR(a.tint, b.tint, 1e-5);
    EXPECT_NEAR(a.hue, c.hue, 1e-3);
}

TEST(Skin, HueTintFromYuvPlanesMatchesHandValues) {
    for (const Case& c : kCases) {
        double y, u, v;
        toYuv(c.r, c.g, c.b, y, u, v);
        const auto u8 = static_cast<uint8_t>(std::lround(std::clamp(u, 0.0, 255.0)));
        const auto v8 = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
        const HueTint ht = hueTintFromYuv(u8, v8);
        // 8-bit chroma rounding moves the angles a little; saturated colours stay within 1 deg.
        double dh = std::fabs(ht.hue - c.hue);
        dh = std::min(dh, 360.0 - dh);
        EXPECT_LT(dh, c.r == 200 ? 2.5 : 1.0) << c.r << "," << c.g << "," << c.b;
        EXPECT_NEAR(ht.tint, c.tint, c.r == 200 ? 0.01 : 0.004) << c.r << "," << c.g << "," << c.b;
    }
    EXPECT_NEAR(chromaMagnitude(131, 124), 5.0f, 1e-5f);
}

TEST(Skin, RgbToYuv420UsesLimitedRangeAndAveragesChroma) {
    RgbImage rgb;
    rgb.width = 4;
    rgb.height = 2;
    rgb.pixels.assign(4 * 2 * 3, 0);
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y) {
            uint8_t* p = rgb.row(y) + 3 * x;
            p[0] = 255;  // left block: white
            p[1] = 255;
            p[2] = 255;
        }
    Yuv420Image yuv;
    rgbToYuv420(rgb, yuv);
    ASSERT_EQ(yuv.u.width(), 2);
    EXPECT_EQ(yuv.y(0, 0), 235);  // white
    EXPECT_EQ(yuv.y(3, 1), 16);   // black
    EXPECT_EQ(yuv.u(0, 0), 128);
    EXPECT_EQ(yuv.v(1, 0), 128);
}

TEST(Skin, TrainerLearnsTheLabelledColourAndTheGate) {
    SkinTrainer trainer;
    double y, u, v;
    // Skin: one tone; background: a blue and a green, many more pixels.
    toYuv(200, 150, 120, y, u, v);
    for (int i = 0; i < 2000; ++i)
        trainer.addPixel(static_cast<uint8_t>(y), static_cast<uint8_t>(u), static_cast<uint8_t>(v),
                         true);
    double by, bu, bv, gy, gu, gv;
    toYuv(60, 90, 200, by, bu, bv);
    toYuv(60, 160, 60, gy, gu, gv);
    for (int i = 0; i < 20000; ++i) {
        trainer.addPixel(static_cast<uint8_t>(by), static_cast<uint8_t>(bu),
                         static_cast<uint8_t>(bv), false);
        trainer.addPixel(static_cast<uint8_t>(gy), static_cast<uint8_t>(gu),
                         static_cast<uint8_t>(gv), false);
    }
    auto model = trainer.build();
    ASSERT_TRUE(model.ok()) << model.error();
    const auto py = static_cast<uint8_t>(y), pu = static_cast<uint8_t>(u),
               pv = static_cast<uint8_t>(v);
    EXPECT_EQ(model->probability(py, pu, pv), 255);
    EXPECT_EQ(model->probability(static_cast<uint8_t>(by), static_cast<uint8_t>(bu),
                                 static_cast<uint8_t>(bv)),
              0);
    EXPECT_EQ(model->probability(static_cast<uint8_t>(gy), static_cast<uint8_t>(gu),
                                 static_cast<uint8_t>(gv)),
              0);
    // Grey and too dark pixels are gated out whatever their hue.
    EXPECT_EQ(model->probability(py, 128, 129), 0);
    EXPECT_EQ(model->probability(10, pu, pv), 0);
    // The gate brackets the skin sample's chroma magnitude.
    const float c = chromaMagnitude(pu, pv);
    EXPECT_LE(model->gate().minChroma, c);
    EXPECT_GE(model->gate().maxChroma, c - 1);
}

TEST(Skin, ShippedTableSeparatesSkinFromSkyAndFoliage) {
    auto model = SkinModel::load(kAssets + "/skin_ht.bin");
    ASSERT_TRUE(model.ok()) << model.error();
    auto p = [&](double r, double g, double b) {
        double y, u, v;
        toYuv(r, g, b, y, u, v);
        return model->probability(static_cast<uint8_t>(y), static_cast<uint8_t>(std::lround(u)),
                                  static_cast<uint8_t>(std::lround(v)));
    };
    EXPECT_GT(p(200, 150, 120), 100);  // light skin
    EXPECT_GT(p(150, 100, 80), 100);   // darker skin
    EXPECT_LT(p(90, 140, 220), 20);    // sky
    EXPECT_LT(p(60, 140, 60), 20);     // foliage
    EXPECT_EQ(p(128, 128, 128), 0);    // grey
}

TEST(Skin, ProbabilityMapAndBlobFindTheSkinSquare) {
    auto skin = SkinModel::load(kAssets + "/skin_ht.bin");
    auto eig = Eigenfaces::load(kAssets + "/eigenfaces.bin");
    ASSERT_TRUE(skin.ok() && eig.ok());
    RgbImage rgb;
    rgb.width = 320;
    rgb.height = 240;
    rgb.pixels.assign(320 * 240 * 3, 0);
    for (int y = 0; y < 240; ++y)
        for (int x = 0; x < 320; ++x) {
            uint8_t* q = rgb.row(y) + 3 * x;
            const bool in = x >= 120 && x < 200 && y >= 60 && y < 160;
            q[0] = in ? 200 : 90;
            q[1] = in ? 150 : 140;
            q[2] = in ? 120 : 220;
        }
    Yuv420Image yuv;
    rgbToYuv420(rgb, yuv);
    GrayImage map;
    skin->probabilityMap(yuv.view(), 2, map);
    ASSERT_EQ(map.width(), 80);
    ASSERT_EQ(map.height(), 60);
    EXPECT_GT(map(40, 27), 100);  // inside: chroma (80, 55) -> luma (160, 110)
    EXPECT_LT(map(5, 5), 20);     // sky
    auto det = FaceDetector::create(std::move(*skin), std::move(*eig), DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    std::array<Detection, 4> out;
    (void)det->detect(yuv.view(), out);
    ASSERT_EQ(det->blobs().size(), 1u);
    const Box b = det->blobs()[0];
    EXPECT_NEAR(b.x, 120, 8);
    EXPECT_NEAR(b.y, 60, 8);
    EXPECT_NEAR(b.w, 80, 12);
    EXPECT_NEAR(b.h, 100, 12);
}

}  // namespace
}  // namespace am::vision
