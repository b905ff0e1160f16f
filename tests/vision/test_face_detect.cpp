// Face detection on real photos with ground truth (tests/data/faces, see its README):
// recall at IoU >= 0.5 against the 68-landmark boxes, false detections per image, the same
// numbers for OpenCV's Haar cascade on the same luma planes, and a leave-one-image-out run
// in which the skin table never saw the image it is tested on.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "test_data.h"
#include "vision/face_detector.h"
#include "vision/skin_labels.h"

#ifdef AM_HAVE_OPENCV
#include <opencv2/objdetect.hpp>
// The cascade path comes from CMake (AM_HAAR_CASCADE); Debian's path is the fallback.
#ifdef AM_HAAR_CASCADE
#define AM_HAAR_CASCADE_PATH AM_HAAR_CASCADE
#else
#define AM_HAAR_CASCADE_PATH "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml"
#endif
#endif

namespace am::vision {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets";

struct TestImage {
    std::string path;
    std::vector<LabelledFace> faces;  // with 68 landmarks
    std::vector<Box> unlabelled;      // faces present but not annotated (not false if found)
    Yuv420Image yuv;
};

std::vector<TestImage> loadTestImages() {
    std::vector<TestImage> out;
    auto add = [&](const LabelledImage& li) {
        TestImage t;
        t.path = li.path;
        t.faces = li.faces;
        auto rgb = loadRgb(li.path);
        if (!rgb) return;
        rgbToYuv420(*rgb, t.yuv);
        out.push_back(std::move(t));
    };
    auto xml = loadDlibXml(test::dataPath("faces/training_with_face_landmarks.xml"));
    if (xml)
        for (const auto& li : *xml) add(li);
    for (const char* pts : {"faces/breakingbad_half.pts", "faces/einstein.pts"}) {
        auto li = loadPts(test::dataPath(pts));
        if (li) add(*li);
    }
    // The second man in breakingbad has no landmarks; his face box was marked by hand
    // (README) so that finding him is not counted as a false detection, for either detector.
    for (TestImage& t : out)
        if (t.path.find("breakingbad_half") != std::string::npos) t.unlabelled.push_back(Box{318, 110, 97, 105});
    LabelledImage dogs;
    dogs.path = test::dataPath("faces/dogs.jpg");
    add(dogs);
    return out;
}

float iou(const Box& a, const Box& b) {
    const int x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
    const int x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
    const float inter = static_cast<float>(std::max(0, x1 - x0)) * static_cast<float>(std::max(0, y1 - y0));
    const float uni = static_cast<float>(a.w * a.h + b.w * b.h) - inter;
    return uni > 0 ? inter / uni : 0.0f;
}

struct Score {
    int faces = 0, found = 0;      // all annotated faces
    int faces60 = 0, found60 = 0;  // faces at least 60 px wide
    int falses = 0, images = 0, dogFalses = 0;
    double recall() const { return faces ? static_cast<double>(found) / faces : 0; }
    double recall60() const { return faces60 ? static_cast<double>(found60) / faces60 : 0; }
    double falsesPerImage() const { return images ? static_cast<double>(falses) / images : 0; }
};

void accumulate(Score& s, const TestImage& img, const std::vector<Box>& found) {
    ++s.images;
    for (const LabelledFace& f : img.faces) {
        const Box gt = f.landmarkBox();
        bool hit = false;
        for (const Box& d : found) hit = hit || iou(d, gt) >= 0.5f;
        ++s.faces;
        s.found += hit;
        if (gt.w >= 60) {
            ++s.faces60;
            s.found60 += hit;
        }
    }
    for (const Box& d : found) {
        float best = 0;
        for (const LabelledFace& f : img.faces) best = std::max(best, iou(d, f.landmarkBox()));
        for (const Box& u : img.unlabelled) best = std::max(best, iou(d, u));
        if (best < 0.5f) {
            ++s.falses;
            if (img.faces.empty()) ++s.dogFalses;
        }
    }
}

void print(const char* name, const Score& s) {
    std::printf("[%s] recall %d/%d = %.2f (faces >= 60 px: %d/%d = %.2f), false detections %d in %d "
                "images = %.2f per image (dogs.jpg: %d)\n",
                name, s.found, s.faces, s.recall(), s.found60, s.faces60, s.recall60(), s.falses,
                s.images, s.falsesPerImage(), s.dogFalses);
}

std::vector<Box> runDetector(FaceDetector& det, const TestImage& img) {
    std::array<Detection, 32> out;
    const int n = det.detect(img.yuv.view(), out);
    std::vector<Box> boxes;
    for (int i = 0; i < n; ++i) boxes.push_back(out[i].box);
    return boxes;
}

class FaceDetect : public ::testing::Test {
protected:
    static void SetUpTestSuite() { images_ = new std::vector<TestImage>(loadTestImages()); }
    static void TearDownTestSuite() {
        delete images_;
        images_ = nullptr;
    }
    static std::vector<TestImage>* images_;
};
std::vector<TestImage>* FaceDetect::images_ = nullptr;

TEST_F(FaceDetect, FixturesArePresent) {
    ASSERT_EQ(images_->size(), 7u) << "tests/data/faces is incomplete";
    int faces = 0;
    for (const auto& t : *images_) faces += static_cast<int>(t.faces.size());
    EXPECT_EQ(faces, 20);
}

// Shipped assets. The skin table was trained on the colour photos used here (all but
// dogs.jpg and the grey einstein.jpg), so this is a training-set number for the skin part;
// the eigenfaces never saw these photos. See LeaveOneImageOut for the held-out number.
TEST_F(FaceDetect, ShippedAssetsOnAnnotatedPhotos) {
    auto det = FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    Score s;
    for (const TestImage& img : *images_) accumulate(s, img, runDetector(*det, img));
    print("ours, shipped skin table", s);
    RecordProperty("recall60", std::to_string(s.recall60()));
    RecordProperty("falsesPerImage", std::to_string(s.falsesPerImage()));
    EXPECT_EQ(s.faces60, 7);
    EXPECT_GE(s.found60, 5);              // measured 5 of 7 (einstein.jpg is grey: no skin)
    EXPECT_LE(s.falsesPerImage(), 1.5);   // measured 9 in 7 images
    EXPECT_LE(s.dogFalses, 1);            // measured 1
}

// The skin table trained on every annotated photo except the one tested (leave one image
// out); the eigenfaces are the shipped ones (ORL + dlib johns, never these photos).
TEST_F(FaceDetect, LeaveOneImageOutSkinTable) {
    auto eigen = Eigenfaces::load(kAssets + "/eigenfaces.bin");
    ASSERT_TRUE(eigen.ok()) << eigen.error();
    Score s;
    GrayImage mask;
    for (size_t test = 0; test < images_->size(); ++test) {
        SkinTrainer trainer;
        for (size_t i = 0; i < images_->size(); ++i) {
            const TestImage& t = (*images_)[i];
            if (i == test || t.faces.empty()) continue;
            mask.resize(t.yuv.u.width(), t.yuv.u.height());
            mask.fill(0);
            for (const LabelledFace& f : t.faces) rasteriseSkin(f, 2.0f, mask);
            trainer.addImage(t.yuv.view(), mask.view());
        }
        auto skin = trainer.build();
        ASSERT_TRUE(skin.ok()) << skin.error();
        auto det = FaceDetector::create(std::move(*skin), *eigen, DetectorParams{});
        ASSERT_TRUE(det.ok()) << det.error();
        accumulate(s, (*images_)[test], runDetector(*det, (*images_)[test]));
    }
    print("ours, leave-one-image-out skin table", s);
    RecordProperty("recall60", std::to_string(s.recall60()));
    EXPECT_GE(s.found60, 4);
    EXPECT_LE(s.falsesPerImage(), 2.0);
}

// Faces score closer to face space than windows on a face-free photo.
TEST_F(FaceDetect, EigenScoresFacesBetterThanDogWindows) {
    auto det = FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    double faceDffs = 0, dogDffs = 0;
    int nf = 0, nd = 0;
    for (const TestImage& img : *images_) {
        if (img.faces.empty()) {
            for (int y = 0; y + 120 < img.yuv.y.height(); y += 60)
                for (int x = 0; x + 120 < img.yuv.y.width(); x += 60) {
                    dogDffs += det->verify(img.yuv.view(), Box{x, y, 120, 126}).dffs;
                    ++nd;
                }
            continue;
        }
        for (const LabelledFace& f : img.faces) {
            faceDffs += det->verify(img.yuv.view(), f.landmarkBox()).dffs;
            ++nf;
        }
    }
    ASSERT_GT(nf, 0);
    ASSERT_GT(nd, 0);
    std::printf("mean DFFS (K = %d): annotated faces %.3f, dogs.jpg windows %.3f\n",
                det->params().eigenCount, faceDffs / nf, dogDffs / nd);
    EXPECT_LT(faceDffs / nf, dogDffs / nd);
}

TEST_F(FaceDetect, UniformAndGreyFramesGiveNothing) {
    auto det = FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    GrayImage grey(640, 480);
    grey.fill(120);
    Yuv420Image yuv;
    grayToYuv420(grey.view(), yuv);
    EXPECT_FALSE(det->detectBest(yuv.view()).has_value());
    // An empty output span is allowed.
    EXPECT_EQ(det->detect(yuv.view(), std::span<Detection>()), 0);
}

// Odd and tiny frame sizes, and a frame decimated for verification, must be safe and agree.
TEST_F(FaceDetect, OddTinyAndLargeFramesAreSafe) {
    auto det = FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    std::array<Detection, 8> out;
    for (int size : {1, 2, 3, 7, 33, 161}) {
        RgbImage rgb;
        rgb.width = size;
        rgb.height = size + 1;
        rgb.pixels.assign(static_cast<size_t>(rgb.width) * rgb.height * 3, 0);
        for (size_t i = 0; i < rgb.pixels.size(); i += 3) {
            rgb.pixels[i] = 200;  // all skin-coloured
            rgb.pixels[i + 1] = 150;
            rgb.pixels[i + 2] = 120;
        }
        Yuv420Image yuv;
        rgbToYuv420(rgb, yuv);
        const int n = det->detect(yuv.view(), out);
        EXPECT_GE(n, 0);
        EXPECT_LE(n, 8);
    }
    // The 960-wide breakingbad frame is verified on a luma decimated by 2 (lumaMaxWidth 640):
    // boxes still come back in full-resolution pixels, inside the frame.
    for (const TestImage& img : *images_) {
        const int n = det->detect(img.yuv.view(), out);
        for (int i = 0; i < n; ++i) {
            EXPECT_GE(out[i].box.x + out[i].box.w, 0);
            EXPECT_LE(out[i].box.x, img.yuv.y.width());
            EXPECT_LE(out[i].box.y, img.yuv.y.height());
            EXPECT_GT(out[i].score, 0.0f);
            EXPECT_LE(out[i].score, 1.0f);
            if (i > 0) {
                EXPECT_GE(out[i - 1].score, out[i].score);
            }
        }
    }
}

TEST_F(FaceDetect, LoadNamesTheBadFile) {
    auto det = FaceDetector::load(kAssets + "/eigenfaces.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_FALSE(det.ok());
    EXPECT_NE(det.error().find("eigenfaces.bin: wrong asset kind 'EIGF', expected 'SKHT'"), std::string::npos)
        << det.error();
    DetectorParams p;
    EXPECT_TRUE(setDetectorParam(p, "maxDffs", "0.4").ok());
    EXPECT_FLOAT_EQ(p.maxDffs, 0.4f);
    EXPECT_FALSE(setDetectorParam(p, "maxDfs", "0.4").ok());
    EXPECT_FALSE(setDetectorParam(p, "maxDffs", "x").ok());
}

#ifdef AM_HAVE_OPENCV
// OpenCV's Haar cascade (default parameters) on the same luma planes and the same scoring.
TEST_F(FaceDetect, ComparedWithTheOpenCvCascade) {
    cv::CascadeClassifier cascade;
    if (!cascade.load(AM_HAAR_CASCADE_PATH)) GTEST_SKIP() << "no " << AM_HAAR_CASCADE_PATH;
    auto det = FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    Score ours, haar, haar40;
    for (const TestImage& img : *images_) {
        accumulate(ours, img, runDetector(*det, img));
        const cv::Mat y(img.yuv.y.height(), img.yuv.y.width(), CV_8U, const_cast<uint8_t*>(img.yuv.y.data()),
                        static_cast<size_t>(img.yuv.y.stride()));
        for (int minSize : {0, 40}) {
            std::vector<cv::Rect> rects;
            cascade.detectMultiScale(y, rects, 1.1, 3, 0, cv::Size(minSize, minSize));
            std::vector<Box> boxes;
            for (const cv::Rect& r : rects) boxes.push_back(Box{r.x, r.y, r.width, r.height});
            accumulate(minSize ? haar40 : haar, img, boxes);
        }
    }
    print("ours", ours);
    print("OpenCV Haar cascade", haar);
    print("OpenCV Haar cascade, minSize 40 (as our minFaceWidth)", haar40);
    EXPECT_LE(ours.falses, haar.falses);
}
#endif

}  // namespace
}  // namespace am::vision
