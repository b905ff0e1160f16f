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
    // Measured 0.071 (einstein, an old grey photo) at the labelled points; the non-faces the
    // tracker met gave 0.035 and less (tests/integration/test_tracker_bu.cpp, tests/app).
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

}  // namespace
}  // namespace am::vision
