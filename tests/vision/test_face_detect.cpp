// Face detection on real photos with ground truth (tests/data/faces, see its README):
// recall at IoU >= 0.5 against the 68-landmark boxes, false detections per image, the same
// numbers for OpenCV's Haar cascade on the same luma planes, and a leave-one-image-out run
// in which the skin table never saw the image it is tested on.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "ci_skip.h"
#include "core/image_io.h"
#include "test_data.h"
#include "vision/face_detector.h"
#include "vision/landmarks.h"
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
        if (t.path.find("breakingbad_half") != std::string::npos)
            t.unlabelled.push_back(Box{318, 110, 97, 105});
    LabelledImage dogs;
    dogs.path = test::dataPath("faces/dogs.jpg");
    add(dogs);
    return out;
}

float iou(const Box& a, const Box& b) {
    const int x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
    const int x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
    const float inter =
        static_cast<float>(std::max(0, x1 - x0)) * static_cast<float>(std::max(0, y1 - y0));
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

// Adds one image's result to s; with a name, also prints the image's own numbers.
void accumulate(Score& s, const TestImage& img, const std::vector<Box>& found,
                const char* name = nullptr) {
    ++s.images;
    int faces = 0, hits = 0, faces60 = 0, hits60 = 0, falses = 0;
    for (const LabelledFace& f : img.faces) {
        const Box gt = f.landmarkBox();
        bool hit = false;
        for (const Box& d : found) hit = hit || iou(d, gt) >= 0.5f;
        ++faces;
        hits += hit;
        if (gt.w >= 60) {
            ++faces60;
            hits60 += hit;
        }
    }
    for (const Box& d : found) {
        float best = 0;
        for (const LabelledFace& f : img.faces) best = std::max(best, iou(d, f.landmarkBox()));
        for (const Box& u : img.unlabelled) best = std::max(best, iou(d, u));
        falses += best < 0.5f;
    }
    s.faces += faces;
    s.found += hits;
    s.faces60 += faces60;
    s.found60 += hits60;
    s.falses += falses;
    if (img.faces.empty()) s.dogFalses += falses;
    if (name) {
        const size_t slash = img.path.rfind('/');
        std::printf("[%s]   %-22s recall %d/%d (faces >= 60 px: %d/%d), false detections %d\n",
                    name, img.path.c_str() + (slash == std::string::npos ? 0 : slash + 1), hits,
                    faces, hits60, faces60, falses);
    }
}

void print(const char* name, const Score& s) {
    std::printf(
        "[%s] recall %d/%d = %.2f (faces >= 60 px: %d/%d = %.2f), false detections %d in %d "
        "images = %.2f per image (dogs.jpg: %d)\n",
        name, s.found, s.faces, s.recall(), s.found60, s.faces60, s.recall60(), s.falses, s.images,
        s.falsesPerImage(), s.dogFalses);
}

std::vector<Box> runDetector(FaceDetector& det, const TestImage& img, LandmarkDetector* verifier) {
    std::array<Detection, 32> out;
    const int n = det.detect(img.yuv.view(), out, verifier);
    std::vector<Box> boxes;
    for (int i = 0; i < n; ++i) boxes.push_back(out[i].box);
    return boxes;
}

class FaceDetect : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        images_ = new std::vector<TestImage>(loadTestImages());
        auto lm = LandmarkDetector::load(kAssets + "/landmarks.bin");
        if (lm) landmarks_ = new LandmarkDetector(std::move(*lm));
    }
    static void TearDownTestSuite() {
        delete images_;
        images_ = nullptr;
        delete landmarks_;
        landmarks_ = nullptr;
    }
    void SetUp() override { ASSERT_NE(landmarks_, nullptr) << "cannot load assets/landmarks.bin"; }
    static std::vector<TestImage>* images_;
    static LandmarkDetector* landmarks_;  // the grey frames' verifier, as the tracker passes it
};
std::vector<TestImage>* FaceDetect::images_ = nullptr;
LandmarkDetector* FaceDetect::landmarks_ = nullptr;

TEST_F(FaceDetect, FixturesArePresent) {
    ASSERT_EQ(images_->size(), 7u) << "tests/data/faces is incomplete";
    int faces = 0;
    for (const auto& t : *images_) faces += static_cast<int>(t.faces.size());
    EXPECT_EQ(faces, 20);
}

// Shipped assets. The skin table was trained on the colour photos used here (all but
// dogs.jpg and the grey einstein.jpg), so this is a training-set number for the skin part;
// the eigenfaces never saw these photos, the landmark cascade (the grey frames' verifier)
// was trained on them. See LeaveOneImageOut for the held-out number. Issue 3's target:
// recall >= 90% at IoU >= 0.5 on the annotated faces >= 60 px wide, with fewer false
// detections than the cascade (ComparedWithTheOpenCvCascade).
TEST_F(FaceDetect, ShippedAssetsOnAnnotatedPhotos) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    Score s;
    for (const TestImage& img : *images_)
        accumulate(s, img, runDetector(*det, img, landmarks_), "ours");
    print("ours, shipped skin table", s);
    RecordProperty("recall60", std::to_string(s.recall60()));
    RecordProperty("falsesPerImage", std::to_string(s.falsesPerImage()));
    EXPECT_EQ(s.faces60, 7);
    EXPECT_GE(s.recall60(), 0.9);  // measured 7 of 7 (einstein.jpg through the grey path)
    EXPECT_LE(s.falses, 9);        // measured 9 in 7 images (the cascade: 11)
    EXPECT_LE(s.dogFalses, 1);     // measured 1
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
        accumulate(s, (*images_)[test], runDetector(*det, (*images_)[test], landmarks_),
                   "ours, leave-one-out");
    }
    print("ours, leave-one-image-out skin table", s);
    RecordProperty("recall60", std::to_string(s.recall60()));
    EXPECT_GE(s.found60, 4);
    EXPECT_LE(s.falsesPerImage(), 2.0);
}

// Faces score closer to face space than windows on a face-free photo.
TEST_F(FaceDetect, EigenScoresFacesBetterThanDogWindows) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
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

// The saturation gate: H and T see only the chroma direction, so a bright wall faintly tinted
// like skin (BU clip: Y 211, U 120, V 140, saturation 0.07) has a skin hue; the gate removes it
// and keeps the face's skin (BU clip cheek: Y 105, U 108, V 156, saturation 0.39).
TEST_F(FaceDetect, SaturationGateRejectsAPaleWallWithASkinHue) {
    auto skin = SkinModel::load(kAssets + "/skin_ht.bin");
    ASSERT_TRUE(skin.ok()) << skin.error();
    EXPECT_GT(skin->probability(211, 120, 140), 0);
    EXPECT_GT(skin->probability(105, 108, 156), 0);
    skin->setMinSaturation(DetectorParams{}.skinMinSaturation);
    EXPECT_EQ(skin->probability(211, 120, 140), 0);
    EXPECT_GT(skin->probability(105, 108, 156), 0);
    skin->setMinSaturation(0);
    EXPECT_GT(skin->probability(211, 120, 140), 0);
}

TEST_F(FaceDetect, UniformAndGreyFramesGiveNothing) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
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
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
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

// A colourless frame: without a verifier the detector finds nothing (the eigenfaces alone
// rank background windows above a grey face); with the landmark verifier Einstein is found
// and nothing else.
TEST_F(FaceDetect, GreyPhotoNeedsTheLandmarkVerifier) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    const auto it = std::find_if(images_->begin(), images_->end(), [](const TestImage& t) {
        return t.path.find("einstein") != std::string::npos;
    });
    ASSERT_NE(it, images_->end());
    EXPECT_TRUE(runDetector(*det, *it, nullptr).empty());
    const std::vector<Box> found = runDetector(*det, *it, landmarks_);
    ASSERT_EQ(found.size(), 1u);
    const Box gt = it->faces.at(0).landmarkBox();
    std::printf(
        "[grey] einstein.jpg: %d,%d %dx%d, IoU %.2f with the landmark box, %d windows scored\n",
        found[0].x, found[0].y, found[0].w, found[0].h, iou(found[0], gt), det->windowsScored());
    EXPECT_GE(iou(found[0], gt), 0.8f);  // measured 0.97: the box is the fitted landmarks'
}

// After a first call on each frame size, detect() allocates nothing: colour frames (skin blobs,
// window search) and a grey frame (the whole-frame scan and the landmark verification).
TEST_F(FaceDetect, DetectAllocatesNothingAfterTheFirstFrame) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    std::array<Detection, 8> out;
    for (const TestImage& img : *images_) det->detect(img.yuv.view(), out, landmarks_);  // warm-up
    const long before = test::allocations();
    int found = 0;
    for (const TestImage& img : *images_) found += det->detect(img.yuv.view(), out, landmarks_);
    EXPECT_EQ(test::allocations() - before, 0);
    EXPECT_GT(found, 7);  // the same detections as ShippedAssetsOnAnnotatedPhotos
}

// The grey path on grey copies of every photo (chroma set to 128): what it finds, and that
// it is not fooled by the dogs and the backgrounds.
TEST_F(FaceDetect, GreyCopiesOfThePhotos) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    Score s;
    for (const TestImage& img : *images_) {
        TestImage grey;
        grey.path = img.path;
        grey.faces = img.faces;
        grey.unlabelled = img.unlabelled;
        grayToYuv420(img.yuv.y.view(), grey.yuv);
        accumulate(s, grey, runDetector(*det, grey, landmarks_), "grey");
    }
    print("ours, grey copies", s);
    EXPECT_GE(s.found, 5);    // measured 6 of 20
    EXPECT_GE(s.found60, 2);  // measured 2 of 7
    EXPECT_LE(s.falses, 1);   // measured 0
    EXPECT_EQ(s.dogFalses, 0);
}

// The takeover's search (detectElsewhere): the blobs of a face already tracked are left out,
// the other faces of the picture are still found, and a grey frame gives nothing.
TEST_F(FaceDetect, ElsewhereLeavesTheTrackedFaceOut) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    const TestImage* group = nullptr;
    for (const TestImage& img : *images_)
        if (img.path.find("2008_001322") != std::string::npos) group = &img;
    ASSERT_NE(group, nullptr);
    std::array<Detection, 8> all, others;
    const int n = det->detect(group->yuv.view(), all);
    ASSERT_GE(n, 3) << "the three faces of 2008_001322.jpg";
    const Box tracked = all[0].box;
    const int m = det->detectElsewhere(group->yuv.view(), others, tracked);
    EXPECT_EQ(m, n - 1);
    for (int i = 0; i < m; ++i) {
        EXPECT_LT(iou(others[i].box, tracked), 0.1f) << "the tracked face was searched again";
        bool found = false;
        for (int k = 1; k < n; ++k) found = found || iou(others[i].box, all[k].box) > 0.9f;
        EXPECT_TRUE(found) << "a face the full search did not give";
    }
    TestImage grey;
    grayToYuv420(group->yuv.y.view(), grey.yuv);
    EXPECT_EQ(det->detectElsewhere(grey.yuv.view(), others, tracked), 0);
}

TEST_F(FaceDetect, LoadNamesTheBadFile) {
    auto det = FaceDetector::load(kAssets + "/eigenfaces.bin", kAssets + "/eigenfaces.bin",
                                  DetectorParams{});
    ASSERT_FALSE(det.ok());
    EXPECT_NE(det.error().find("eigenfaces.bin: wrong asset kind 'EIGF', expected 'SKHT'"),
              std::string::npos)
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
    if (!cascade.load(AM_HAAR_CASCADE_PATH)) AM_SKIP_UNLESS_CI("no " << AM_HAAR_CASCADE_PATH);
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    Score ours, haar, haar40;
    for (const TestImage& img : *images_) {
        accumulate(ours, img, runDetector(*det, img, landmarks_), "ours");
        const cv::Mat y(img.yuv.y.height(), img.yuv.y.width(), CV_8U,
                        const_cast<uint8_t*>(img.yuv.y.data()),
                        static_cast<size_t>(img.yuv.y.stride()));
        for (int minSize : {0, 40}) {
            std::vector<cv::Rect> rects;
            cascade.detectMultiScale(y, rects, 1.1, 3, 0, cv::Size(minSize, minSize));
            std::vector<Box> boxes;
            for (const cv::Rect& r : rects) boxes.push_back(Box{r.x, r.y, r.width, r.height});
            accumulate(minSize ? haar40 : haar, img, boxes, minSize ? "haar minSize 40" : "haar");
        }
    }
    print("ours", ours);
    print("OpenCV Haar cascade", haar);
    print("OpenCV Haar cascade, minSize 40 (as our minFaceWidth)", haar40);
    // Issue 3: fewer false detections than the cascade (measured 9 against 11), and against
    // the cascade held to our minimum face size too (11); on the faces at least 60 px wide,
    // at least the cascade's recall at either setting (measured 7/7 against 4/7 and 4/7).
    EXPECT_LT(ours.falses, haar.falses);
    EXPECT_LT(ours.falses, haar40.falses);
    EXPECT_GE(ours.found60, haar.found60);
    EXPECT_GE(ours.found60, haar40.found60);
}

#endif

// The real BU head-tracking clip (tests/data/bu_ssm9/ssm9.mpg, 320x240 colour). test_vision
// does not link hal, so the frames are decoded by the ffmpeg program into raw I420 (the same
// libavcodec decoder hal's file camera uses; MPEG-1 is I420 already, so no conversion). The
// face boxes were measured by hand on frames 0, 30, 60 and 90 (landmark-box convention: jaw
// contour at eye level, brow top to chin), in 320x240 pixels.
struct BuFrame {
    int index;
    Box face;
};
constexpr BuFrame kBuFrames[] = {{0, Box{130, 110, 62, 72}},
                                 {30, Box{108, 112, 75, 75}},
                                 {60, Box{79, 115, 74, 75}},
                                 {90, Box{115, 115, 77, 72}}};

// Decodes the clip and runs detectBest on each of kBuFrames; ious receives the IoU of the best
// box with the hand-measured face (0 without a detection). False when ffmpeg is missing.
bool runOnBuClip(FaceDetector& det, std::vector<float>& ious) {
    const std::string cmd = "ffmpeg -v error -i '" + test::dataPath("bu_ssm9/ssm9.mpg") +
                            "' -f rawvideo -pix_fmt yuv420p - 2>/dev/null";
    FILE* pipe = popen(cmd.c_str(), "r");
    if (!pipe) return false;
    const int w = 320, h = 240, cw = 160, ch = 120;
    std::vector<uint8_t> buf(static_cast<size_t>(w * h + 2 * cw * ch));
    Yuv420Image yuv;
    yuv.y.resize(w, h);
    yuv.u.resize(cw, ch);
    yuv.v.resize(cw, ch);
    ious.clear();
    size_t next = 0;
    for (int frame = 0;
         next < std::size(kBuFrames) && std::fread(buf.data(), 1, buf.size(), pipe) == buf.size();
         ++frame) {
        if (frame != kBuFrames[next].index) continue;
        for (int y = 0; y < h; ++y) std::copy_n(buf.data() + y * w, w, yuv.y.row(y));
        for (int y = 0; y < ch; ++y) {
            std::copy_n(buf.data() + w * h + y * cw, cw, yuv.u.row(y));
            std::copy_n(buf.data() + w * h + cw * ch + y * cw, cw, yuv.v.row(y));
        }
        const auto best = det.detectBest(yuv.view());
        const float overlap = best ? iou(best->box, kBuFrames[next].face) : 0.0f;
        std::printf("[BU ssm9] frame %d: best box %d,%d,%d,%d score %.3f, IoU with the face %.2f\n",
                    frame, best ? best->box.x : 0, best ? best->box.y : 0, best ? best->box.w : 0,
                    best ? best->box.h : 0, best ? best->score : 0.0f, overlap);
        ious.push_back(overlap);
        ++next;
    }
    pclose(pipe);
    return ious.size() == std::size(kBuFrames);
}

// The tracker's SEARCH state needs the detector's best box on the face, not the background
// (before the saturation gate, DetectorParams::skinMinSaturation, the face's skin blob merged
// with the warm white wall and the best boxes lay on the bookshelf).
TEST_F(FaceDetect, BuClipBestBoxIsTheFace) {
    auto det =
        FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", DetectorParams{});
    ASSERT_TRUE(det.ok()) << det.error();
    std::vector<float> ious;
    if (!runOnBuClip(*det, ious)) FAIL() << "cannot decode ssm9.mpg with the ffmpeg program";
    int onFace = 0;
    for (float v : ious) onFace += v >= 0.5f;
    std::printf("[BU ssm9] best box on the face (IoU >= 0.5) in %d of %zu frames\n", onFace,
                ious.size());
    // Measured IoU 0.53, 0.66, 0.73, 0.66 (frame 0 is the closest: the box takes in the hair
    // and the left ear).
    for (size_t i = 0; i < ious.size(); ++i)
        EXPECT_GE(ious[i], 0.5f) << "frame " << kBuFrames[i].index;
}

}  // namespace
}  // namespace am::vision
