// Skin from dark to pale: the share of each face's skin that the HT skin table takes for skin,
// as the face detector uses it (its saturation gate and threshold), on every labelled colour
// face of tests/data/faces and on the first frames of the two colour independent clips, with
// each face's skin tone as its individual typology angle (ITA, from CIE L*a*b*: above 55
// deg very light, 41-55 light, 28-41 intermediate, 10-28 tan, -30-10 brown, below -30 dark).
//
// Which figure is which: the shipped table was trained on the labelled photos, so its figures
// there are development figures; the leave-one-image-out table never saw the image it is
// scored on, and no table saw the clips' faces (test figures).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "clip_frames.h"
#include "core/image_io.h"
#include "test_data.h"
#include "vision/face_detector.h"
#include "vision/skin.h"
#include "vision/skin_labels.h"

namespace am::test {
namespace {

using vision::SkinModel;
using vision::Yuv420Image;

struct Face {
    std::string name;
    int image = -1;  // index into the labelled images; -1 for a clip's face
    GrayImage mask;  // chroma-sized, 255 = skin
};

// CIE L*a*b* (D65) of a BT.601 limited-range YUV colour: back to sRGB, linear, XYZ, Lab.
// Returns the ITA in degrees and the lightness L*.
std::array<double, 2> itaOf(double y, double u, double v) {
    const double c = 1.164 * (y - 16);
    double rgb[3] = {c + 1.596 * (v - 128), c - 0.392 * (u - 128) - 0.813 * (v - 128),
                     c + 2.017 * (u - 128)};
    for (double& k : rgb) {
        k = std::clamp(k / 255.0, 0.0, 1.0);
        k = k <= 0.04045 ? k / 12.92 : std::pow((k + 0.055) / 1.055, 2.4);
    }
    const double X = (0.4124 * rgb[0] + 0.3576 * rgb[1] + 0.1805 * rgb[2]) / 0.95047;
    const double Y = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
    const double Z = (0.0193 * rgb[0] + 0.1192 * rgb[1] + 0.9505 * rgb[2]) / 1.08883;
    const auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116; };
    const double L = 116 * f(Y) - 16, b = 200 * (f(Y) - f(Z));
    (void)X;
    return {std::atan2(L - 50, b) * 180 / M_PI, L};
}

const char* toneName(double ita) {
    if (ita > 55) return "very light";
    if (ita > 41) return "light";
    if (ita > 28) return "intermediate";
    if (ita > 10) return "tan";
    if (ita > -30) return "brown";
    return "dark";
}

struct Measure {
    int pixels = 0;
    double ita = 0, lightness = 0;
    double recall = 0;  // share of the face's skin pixels taken for skin
};

Measure measure(const Yuv420Image& img, const GrayImage& mask, const SkinModel& skin,
                int threshold) {
    Measure m;
    double sy = 0, su = 0, sv = 0;
    int hits = 0;
    for (int y = 0; y < mask.height(); ++y)
        for (int x = 0; x < mask.width(); ++x) {
            if (!mask(x, y)) continue;
            const uint8_t Y =
                img.y(std::min(2 * x, img.y.width() - 1), std::min(2 * y, img.y.height() - 1));
            const uint8_t U = img.u(x, y), V = img.v(x, y);
            sy += Y;
            su += U;
            sv += V;
            hits += skin.probability(Y, U, V) >= threshold;
            ++m.pixels;
        }
    if (m.pixels == 0) return m;
    const auto [ita, L] = itaOf(sy / m.pixels, su / m.pixels, sv / m.pixels);
    m.ita = ita;
    m.lightness = L;
    m.recall = static_cast<double>(hits) / m.pixels;
    return m;
}

// The cheeks and nose of a clip's face from its truth feature points (the truth CSV's first
// row): between the outer eye corners and the mouth corners, a tenth of the eye-to-mouth
// height in from the eyes and the mouth.
GrayImage cheekMask(const std::string& truthCsv, int chromaW, int chromaH) {
    std::vector<double> c;
    {
        const std::string text = readFile(truthCsv);
        const size_t row = text.find('\n') + 1;
        std::string line = text.substr(row, text.find('\n', row) - row);
        for (size_t start = 0;;) {
            const size_t comma = line.find(',', start);
            const std::string cell = line.substr(start, comma - start);
            c.push_back(cell.empty() || !(std::isdigit(static_cast<unsigned char>(cell[0])) ||
                                          cell[0] == '-')
                            ? 0.0
                            : std::stod(cell));
            if (comma == std::string::npos) break;
            start = comma + 1;
        }
    }
    GrayImage mask(chromaW, chromaH);
    mask.fill(0);
    if (c.size() < 41) return mask;
    // Columns: 9-10 r_eye_outer, 15-16 r_eye_bottom, 17-18 l_eye_outer, 23-24 l_eye_bottom,
    // 33-34 mouth_right, 35-36 mouth_left.
    const double eyeY = 0.5 * (c[16] + c[24]), mouthY = 0.5 * (c[34] + c[36]);
    const double d = 0.1 * (mouthY - eyeY);
    const std::array<std::array<double, 2>, 4> quad = {
        {{c[9], c[16] + d}, {c[17], c[24] + d}, {c[35], c[36] - d}, {c[33], c[34] - d}}};
    for (int y = 0; y < chromaH; ++y)
        for (int x = 0; x < chromaW; ++x) {
            const double px = 2 * x + 0.5, py = 2 * y + 0.5;
            bool inside = false;
            for (size_t i = 0, j = quad.size() - 1; i < quad.size(); j = i++) {
                const auto& a = quad[i];
                const auto& b = quad[j];
                if ((a[1] > py) != (b[1] > py) &&
                    px < (b[0] - a[0]) * (py - a[1]) / (b[1] - a[1]) + a[0])
                    inside = !inside;
            }
            if (inside) mask(x, y) = 255;
        }
    return mask;
}

TEST(SkinTones, DarkToPaleFacesAreSkin) {
    const vision::DetectorParams detector;  // the threshold and gate the detector uses
    auto shipped = SkinModel::load(std::string(AM_SOURCE_DIR) + "/assets/skin_ht.bin");
    ASSERT_TRUE(shipped.ok()) << shipped.error();
    shipped->setMinSaturation(detector.skinMinSaturation);

    // The labelled colour photos (einstein.jpg is grey) and their faces' skin masks.
    std::vector<vision::LabelledImage> labelled;
    for (const char* file :
         {"faces/training_with_face_landmarks.xml", "faces/breakingbad_half.pts"}) {
        auto l = vision::loadLabels(dataPath(file));
        ASSERT_TRUE(l.ok()) << l.error();
        labelled.insert(labelled.end(), l->begin(), l->end());
    }
    std::vector<Yuv420Image> images;
    std::vector<Face> faces;
    for (size_t i = 0; i < labelled.size(); ++i) {
        auto rgb = loadRgb(labelled[i].path);
        ASSERT_TRUE(rgb.ok()) << rgb.error();
        images.emplace_back();
        vision::rgbToYuv420(*rgb, images.back());
        const std::string base = labelled[i].path.substr(labelled[i].path.find_last_of('/') + 1);
        for (size_t k = 0; k < labelled[i].faces.size(); ++k) {
            Face f{base + "#" + std::to_string(k), static_cast<int>(i),
                   GrayImage(images.back().u.width(), images.back().u.height())};
            f.mask.fill(0);
            vision::rasteriseSkin(labelled[i].faces[k], 2.0f, f.mask);
            faces.push_back(std::move(f));
        }
    }
    // The skin table trained without each image in turn, as avatar-tool train-skin trains it.
    std::vector<SkinModel> leaveOut;
    for (size_t held = 0; held < labelled.size(); ++held) {
        vision::SkinTrainer trainer;
        for (size_t i = 0; i < labelled.size(); ++i) {
            if (i == held) continue;
            GrayImage mask(images[i].u.width(), images[i].u.height());
            mask.fill(0);
            for (const vision::LabelledFace& f : labelled[i].faces)
                vision::rasteriseSkin(f, 2.0f, mask);
            trainer.addImage(images[i].view(), mask.view());
        }
        auto t = trainer.build();
        ASSERT_TRUE(t.ok()) << t.error();
        t->setMinSaturation(detector.skinMinSaturation);
        leaveOut.push_back(std::move(*t));
    }

    struct Row {
        std::string name;
        Measure shipped, heldOut;
        bool clip;
    };
    std::vector<Row> rows;
    for (const Face& f : faces) {
        const Yuv420Image& img = images[static_cast<size_t>(f.image)];
        const Measure a = measure(img, f.mask, *shipped, detector.skinThreshold);
        const Measure b =
            measure(img, f.mask, leaveOut[static_cast<size_t>(f.image)], detector.skinThreshold);
        if (a.pixels >= 20) rows.push_back({f.name, a, b, false});
    }
    for (const char* clip : {"salley", "savage"}) {
        std::string error;
        const auto frames =
            readClip("file:" + dataPath(std::string("independent_clips/") + clip + ".mp4") +
                         "?pace=consumer",
                     error, 1);
        ASSERT_EQ(error, "") << clip;
        ASSERT_EQ(frames.size(), 1u) << clip;
        const Yuv420Image& img = frames[0];
        const GrayImage mask =
            cheekMask(dataPath(std::string("independent_clips/") + clip + "_truth.csv"),
                      img.u.width(), img.u.height());
        const Measure a = measure(img, mask, *shipped, detector.skinThreshold);
        ASSERT_GE(a.pixels, 200) << clip;
        rows.push_back({std::string(clip) + " (clip, frame 0)", a, a, true});
    }
    std::sort(rows.begin(), rows.end(),
              [](const Row& a, const Row& b) { return a.shipped.ita < b.shipped.ita; });
    std::printf("%-32s %6s %6s %-13s %6s %9s %9s\n", "face", "pixels", "ITA", "tone", "L*",
                "shipped", "held out");
    double worstShipped = 1, worstHeldOut = 1;
    for (const Row& r : rows) {
        std::printf("%-32s %6d %6.1f %-13s %6.1f %9.2f %9s\n", r.name.c_str(), r.shipped.pixels,
                    r.shipped.ita, toneName(r.shipped.ita), r.shipped.lightness, r.shipped.recall,
                    r.clip ? "(unseen)" : std::to_string(r.heldOut.recall).substr(0, 4).c_str());
        worstShipped = std::min(worstShipped, r.shipped.recall);
        if (!r.clip) worstHeldOut = std::min(worstHeldOut, r.heldOut.recall);
    }
    std::printf("worst share: shipped table %.2f, leave-one-image-out %.2f\n", worstShipped,
                worstHeldOut);
    ASSERT_GE(rows.size(), 15u);
    // The faces reach from dark (ITA -55) to very light (+68).
    EXPECT_LT(rows.front().shipped.ita, -30);
    EXPECT_GT(rows.back().shipped.ita, 55);
    // Measured (2026-12-18): dark to light faces (ITA up to 55) at least 0.68 of their skin
    // with the shipped table and 0.67 held out; the unseen clips' faces 0.90 (salley, brown)
    // and 1.00 (savage, light). Very light faces are the weak side, 0.37-0.86 (held out
    // 0.36-0.85): their skin is the least saturated, and the detector's saturation gate
    // (chroma / (Y - 16) >= 0.13, which keeps a warm white wall out) cuts it. At a gate of
    // 0.10 they reach 0.86-0.97, but the detector then loses the BU visitor to the wall
    // (assets/README-vision.md). The bounds keep a margin below what was measured.
    for (const Row& r : rows) {
        const bool veryLight = r.shipped.ita > 55;
        const double bound = r.clip ? 0.8 : veryLight ? 0.3 : 0.6;
        EXPECT_GE(r.shipped.recall, bound) << r.name << " (ITA " << r.shipped.ita << ")";
        if (!r.clip) {
            EXPECT_GE(r.heldOut.recall, bound) << r.name << ", table trained without its image";
        }
    }
}

}  // namespace
}  // namespace am::test
