// The tracker's check that a detection is a face (eyeContrast, vision/landmarks.h): the eyes of a
// face are darker than its nose ridge and cheeks, an evenly lit surface has no such
// pattern. The whole tracker is exercised through avatar-mirror (tests/app).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "core/image_io.h"
#include "test_data.h"
#include "vision/skin_labels.h"
#include "vision/tracker.h"

namespace am::vision {
namespace {

Shape68 shapeOf(const LabelledFace& face) {
    Shape68 s;
    for (size_t i = 0; i < 68; ++i) s[i] = {face.points[i][0], face.points[i][1]};
    return s;
}

TEST(Tracker, EyeContrastTellsFacesFromEvenSurfaces) {
    std::vector<LabelledImage> images;
    for (const char* f : {"faces/training_with_face_landmarks.xml", "faces/breakingbad_half.pts",
                          "faces/einstein.pts"}) {
        auto l = loadLabels(test::dataPath(f));
        ASSERT_TRUE(l) << l.error();
        images.insert(images.end(), l->begin(), l->end());
    }
    // The faces the tracker can follow (at least 48 px across; the head model and the LK
    // windows need the pixels) and the small ones, which may fail the check.
    double lowest = 1, lowestSmall = 1;
    int faces = 0, small = 0;
    Shape68 any{};
    for (const LabelledImage& im : images) {
        auto grey = loadGray(im.path);
        ASSERT_TRUE(grey) << grey.error();
        for (const LabelledFace& f : im.faces) {
            if (f.points.size() != 68) continue;
            any = shapeOf(f);
            const double c = eyeContrast(grey->view(), any);
            if (f.landmarkBox().w >= 48) {
                lowest = std::min(lowest, c);
                ++faces;
            } else {
                lowestSmall = std::min(lowestSmall, c);
                ++small;
            }
        }
    }
    std::printf(
        "eye contrast: lowest of %d faces >= 48 px %.3f, of %d smaller ones %.3f (threshold "
        "%.3f)\n",
        faces, lowest, small, lowestSmall, TrackerParams{}.minEyeContrast);
    EXPECT_EQ(faces + small, 20);
    EXPECT_EQ(faces, 8);
    // Measured at the labelled points: 0.234 the lowest of the 8 larger faces, 0.090 of the
    // smaller ones (with the mean over the eyes: 0.071, einstein, and 0.040); the non-faces
    // the tracker met gave 0.035 and less (tests/integration/test_tracker_bu.cpp, tests/app).
    EXPECT_GT(lowest, TrackerParams{}.minEyeContrast + 0.01);

    // A face's shape on an evenly lit surface, flat and with a soft vertical gradient.
    GrayImage flat(500, 480), ramp(500, 480);
    for (int y = 0; y < 480; ++y)
        for (int x = 0; x < 500; ++x) {
            flat(x, y) = 140;
            ramp(x, y) = static_cast<uint8_t>(100 + y / 8);
        }
    EXPECT_LT(std::abs(eyeContrast(flat.view(), any)), 0.005);
    EXPECT_LT(eyeContrast(ramp.view(), any), TrackerParams{}.minEyeContrast);
}

// Dark skin: the white of the eye is brighter than the skin around it, and only the iris
// (and the lash line) is darker. A face's shape painted so: skin 70, each eye's outline
// filled with white 190, a dark iris (30) at its centre. A check on the mean over the eye's
// contour points reads the white and fails (-1.11 here, measured); the eye's darkest sample
// reads 0.67.
TEST(Tracker, EyeContrastHoldsWhereTheWhiteOfTheEyeIsBrighterThanTheSkin) {
    auto labels = loadLabels(test::dataPath("faces/breakingbad_half.pts"));
    ASSERT_TRUE(labels) << labels.error();
    const Shape68 shape = shapeOf(labels->front().faces.front());
    const Box box = shapeBox(shape);
    GrayImage face(box.x + box.w + 20, box.y + box.h + 20);
    face.fill(70);
    for (size_t e : {size_t{36}, size_t{42}}) {
        // The outline's inside (even-odd rule) and the points themselves, white.
        float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
        for (size_t k = 0; k < 6; ++k) {
            x0 = std::min(x0, shape[e + k].x());
            x1 = std::max(x1, shape[e + k].x());
            y0 = std::min(y0, shape[e + k].y());
            y1 = std::max(y1, shape[e + k].y());
        }
        for (int y = static_cast<int>(y0) - 1; y <= static_cast<int>(y1) + 1; ++y)
            for (int x = static_cast<int>(x0) - 1; x <= static_cast<int>(x1) + 1; ++x) {
                bool inside = false;
                for (size_t k = 0, j = 5; k < 6; j = k++) {
                    const Eigen::Vector2f a = shape[e + k], b = shape[e + j];
                    if ((a.y() > static_cast<float>(y)) != (b.y() > static_cast<float>(y)) &&
                        static_cast<float>(x) <
                            (b.x() - a.x()) * (static_cast<float>(y) - a.y()) / (b.y() - a.y()) +
                                a.x())
                        inside = !inside;
                }
                if (inside) face(x, y) = 190;
            }
        for (size_t k = 0; k < 6; ++k)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    face(static_cast<int>(std::lround(shape[e + k].x())) + dx,
                         static_cast<int>(std::lround(shape[e + k].y())) + dy) = 190;
        const Eigen::Vector2f c =
            (shape[e + 1] + shape[e + 2] + shape[e + 4] + shape[e + 5]) / 4.0f;
        for (int dy = -2; dy <= 2; ++dy)
            for (int dx = -2; dx <= 2; ++dx)
                face(static_cast<int>(std::lround(c.x())) + dx,
                     static_cast<int>(std::lround(c.y())) + dy) = 30;
    }
    const double contrast = eyeContrast(face.view(), shape);
    std::printf("eye contrast of the painted dark face: %.3f\n", contrast);
    EXPECT_GT(contrast, TrackerParams{}.minEyeContrast + 0.3);
}

}  // namespace
}  // namespace am::vision
