// Faces in grey video (a mono or IR camera: no skin colour), through the detector as the
// tracker's SEARCH runs it: the independent grey clip (tests/data/independent_clips/
// shimkus_grey.mp4, a face turning over a still picture of a dog's fur) frame by frame, with
// the motion map updated on every frame. Where the video moves is the frame's blob, so the
// face must be found within half a second; a still frame (nothing moves) must get the
// whole-frame scan exactly as a grey photo does.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "clip_frames.h"
#include "core/image_io.h"
#include "motion_map.h"
#include "test_data.h"
#include "vision/face_detector.h"
#include "vision/landmarks.h"
#include "vision/yuv.h"

namespace am::test {
namespace {

using vision::Box;
using vision::Detection;

constexpr int64_t kFrameUs = 33'333;  // the clip's 30 fps
const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets";

// Per frame of the truth CSV: the box of its 17 feature points and the outer eye corners'
// distance (columns: 9-10 r_eye_outer, 17-18 l_eye_outer, then pairs to the nose tip).
struct TruthFace {
    float x0, y0, x1, y1, eyeSpan;
};

std::vector<TruthFace> truthFaces(const std::string& csv) {
    std::vector<TruthFace> out;
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
        std::vector<std::string> cells;
        std::stringstream ss(line);
        for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
        TruthFace t{1e9f, 1e9f, -1e9f, -1e9f, 0};
        for (size_t i = 9; i + 1 < cells.size(); i += 2) {
            if (cells[i].empty() || cells[i + 1].empty()) continue;
            const float x = std::stof(cells[i]), y = std::stof(cells[i + 1]);
            t.x0 = std::min(t.x0, x), t.y0 = std::min(t.y0, y);
            t.x1 = std::max(t.x1, x), t.y1 = std::max(t.y1, y);
        }
        if (cells.size() > 18 && !cells[9].empty() && !cells[17].empty())
            t.eyeSpan = std::stof(cells[17]) - std::stof(cells[9]);
        out.push_back(t);
    }
    return out;
}

// A detection is the face when its centre lies among the feature points and it is as wide as
// a face box is for that eye span (the 68-landmark box is about 1.5 eye spans at frontal).
bool isTheFace(const Box& b, const TruthFace& t) {
    const float cx = b.x + 0.5f * b.w, cy = b.y + 0.5f * b.h;
    const bool centred = cx >= t.x0 && cx <= t.x1 && cy >= t.y0 && cy <= t.y1;
    return centred && b.w >= 1.1f * t.eyeSpan && b.w <= 2.2f * t.eyeSpan;
}

class GreyVideo : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        frames_ = readClip(
            "file:" + dataPath("independent_clips/shimkus_grey.mp4") + "?pace=consumer", error, 30);
        ASSERT_EQ(error, "");
        ASSERT_EQ(frames_.size(), 30u);
        truth_ = truthFaces(dataPath("independent_clips/shimkus_grey_truth.csv"));
        ASSERT_GE(truth_.size(), frames_.size());
        auto det = vision::FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin",
                                              vision::DetectorParams{});
        ASSERT_TRUE(det.ok()) << det.error();
        detector_ = std::move(*det);
        auto lm = vision::LandmarkDetector::load(kAssets + "/landmarks.bin");
        ASSERT_TRUE(lm.ok()) << lm.error();
        landmarks_ = std::move(*lm);
    }

    std::vector<vision::Yuv420Image> frames_;
    std::vector<TruthFace> truth_;
    vision::FaceDetector detector_;
    vision::LandmarkDetector landmarks_;
};

TEST_F(GreyVideo, WhereItMovesIsSearchedAndTheFaceIsFound) {
    vision::MotionMap motion;
    const int cell = 640 / vision::DetectorParams{}.maskMaxWidth;  // as the tracker sets it
    int first = -1, found = 0;
    for (size_t i = 0; i < frames_.size(); ++i) {
        const vision::YuvView view = frames_[i].view();
        motion.update(view.y, cell, static_cast<int64_t>(i) * kFrameUs);
        std::array<Detection, 4> out;
        const int n = detector_.detect(view, out, &landmarks_, &motion);
        bool face = false;
        for (int k = 0; k < n; ++k)
            face = face || isTheFace(out[static_cast<size_t>(k)].box, truth_[i]);
        if (face && first < 0) first = static_cast<int>(i);
        found += face;
    }
    std::printf(
        "grey clip: the face among the detections first at frame %d, in %d of frames %d..29\n",
        first, found, first);
    // Measured: first at frame 13 (the head has turned 3 deg by then), and in 16 of the 17
    // frames from there. The tracker runs the detector on every third frame and starts at 15.
    ASSERT_GE(first, 0) << "the face is never found";
    EXPECT_LE(first, 15);
    EXPECT_GE(found, (30 - first) * 3 / 4);
}

TEST_F(GreyVideo, AStillFrameIsScannedWholeAsAPhotoIs) {
    vision::MotionMap motion;
    for (int i = 0; i < 6; ++i) motion.update(frames_[0].view().y, 4, i * kFrameUs);
    ASSERT_TRUE(motion.ready());
    std::array<Detection, 4> withMotion, without;
    const int n = detector_.detect(frames_[0].view(), withMotion, &landmarks_, &motion);
    const int windows = detector_.windowsScored();
    const int m = detector_.detect(frames_[0].view(), without, &landmarks_);
    EXPECT_EQ(windows, detector_.windowsScored()) << "the same whole-frame scan";
    ASSERT_EQ(n, m);
    for (int k = 0; k < n; ++k) {
        EXPECT_EQ(withMotion[static_cast<size_t>(k)].box.x, without[static_cast<size_t>(k)].box.x);
        EXPECT_EQ(withMotion[static_cast<size_t>(k)].box.w, without[static_cast<size_t>(k)].box.w);
    }
    EXPECT_GT(windows, 1000) << "a grey frame without motion is scanned whole";
}

// A grey copy of a colour frame (chroma 128), mirrored left to right when asked.
vision::Yuv420Image greyCopy(const vision::Yuv420Image& in, bool mirrored) {
    vision::Yuv420Image out;
    out.y = GrayImage(in.y.width(), in.y.height());
    for (int y = 0; y < in.y.height(); ++y) {
        const uint8_t* src = in.y.row(y);
        uint8_t* dst = out.y.row(y);
        if (mirrored)
            std::reverse_copy(src, src + in.y.width(), dst);
        else
            std::copy_n(src, in.y.width(), dst);
    }
    for (GrayImage* c : {&out.u, &out.v}) {
        *c = GrayImage(in.u.width(), in.u.height());
        c->fill(128);
    }
    return out;
}

// The still scan of a grey frame verifies every window by its landmarks, and the eigenfaces
// do not rank what passes (grayFallback): in the grey salley frame a window pane of the wood
// interior behind her (56 px) scores above her face (156 px), on either side of the picture.
// The nearest verified face, the widest, comes first, so a kiosk starts on the visitor.
TEST_F(GreyVideo, AStillScanPutsTheNearestVerifiedFaceFirst) {
    std::string error;
    const std::vector<vision::Yuv420Image> colour =
        readClip("file:" + dataPath("independent_clips/salley.mp4") + "?pace=consumer", error, 1);
    ASSERT_EQ(error, "");
    ASSERT_EQ(colour.size(), 1u);
    const std::vector<TruthFace> truth = truthFaces(dataPath("independent_clips/salley_truth.csv"));
    ASSERT_FALSE(truth.empty());
    const float width = static_cast<float>(colour[0].y.width());
    for (bool mirrored : {false, true}) {
        const vision::Yuv420Image grey = greyCopy(colour[0], mirrored);
        TruthFace t = truth[0];
        if (mirrored) t = TruthFace{width - t.x1, t.y0, width - t.x0, t.y1, t.eyeSpan};
        std::array<Detection, 4> out;
        const int n = detector_.detect(grey.view(), out, &landmarks_);
        std::printf("grey salley frame 0%s: %d detections, first %d,%d %dx%d\n",
                    mirrored ? " (mirrored)" : "", n, out[0].box.x, out[0].box.y, out[0].box.w,
                    out[0].box.h);
        // Measured: 2 detections (the face and the window pane) both ways.
        ASSERT_GE(n, 1);
        EXPECT_TRUE(isTheFace(out[0].box, t)) << (mirrored ? "mirrored" : "as filmed");
    }
}

// An eye, the nose and a nostril make a small face to the eigenfaces and the cascade alike.
// With the basis trained without the clips' people, the still scan of frame 3 of savage's
// grey copy (scripts/accuracy.sh --variants; where a SEARCH that has seen no motion yet scans
// the whole frame) verifies such a window, 52 px wide, and not his 182 px face: the faces
// grown around the verified windows (DetectorParams::grayGrowFactor) find the face it is a
// part of, and it comes first.
TEST_F(GreyVideo, AStillScanFindsTheFaceAVerifiedPartBelongsTo) {
    auto rgb = loadRgb(dataPath("independent_clips/savage_grey_frame3.png"));
    ASSERT_TRUE(rgb.ok()) << rgb.error();
    vision::Yuv420Image grey;
    vision::rgbToYuv420(*rgb, grey);
    const std::vector<TruthFace> truth = truthFaces(dataPath("independent_clips/savage_truth.csv"));
    ASSERT_GE(truth.size(), 4u);
    for (const float grow : {0.0f, vision::DetectorParams{}.grayGrowFactor}) {
        vision::DetectorParams params;
        params.grayGrowFactor = grow;
        auto det = vision::FaceDetector::load(
            kAssets + "/skin_ht.bin", dataPath("held_out/eigenfaces_without_clip_people.bin"),
            params);
        ASSERT_TRUE(det.ok()) << det.error();
        std::array<Detection, 4> out;
        const int n = det->detect(grey.view(), out, &landmarks_);
        ASSERT_GE(n, 1);
        std::printf(
            "grey savage frame 3, held-out basis, grow %.1f: %d detections, first %d,%d "
            "%dx%d\n",
            grow, n, out[0].box.x, out[0].box.y, out[0].box.w, out[0].box.h);
        EXPECT_EQ(isTheFace(out[0].box, truth[3]), grow > 0) << "grow " << grow;
    }
}

}  // namespace
}  // namespace am::test
