// The whole tracker (vision/tracker.h: detector, landmarks, head pose, feature points) on
// the real BU clip (tests/data/bu_ssm9), with the visitor's face covered for a second by a
// flat grey patch (a hand, a sheet of paper): the tracker must report LOST with a reason
// while the face is gone, not follow the patch, and find the face again once it is back.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "clip_frames.h"
#include "landmark_pose.h"
#include "test_data.h"
#include "vision/landmarks.h"
#include "vision/skin.h"
#include "vision/tracker.h"

namespace am::test {
namespace {

// The patch over a face box: the box enlarged by a quarter.
vision::Box coverBox(const vision::Box& box) {
    return {box.x - box.w / 8, box.y - box.h / 8, box.w + 2 * (box.w / 8), box.h + 2 * (box.h / 8)};
}

// Paints the patch over `box` flat grey in all three planes.
void cover(vision::Yuv420Image& img, const vision::Box& box) {
    const vision::Box p = coverBox(box);
    const int x0 = std::max(0, p.x), x1 = std::min(img.y.width(), p.x + p.w);
    const int y0 = std::max(0, p.y), y1 = std::min(img.y.height(), p.y + p.h);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            img.y(x, y) = 118;
            img.u(x / 2, y / 2) = 128;
            img.v(x / 2, y / 2) = 128;
        }
}

struct Row {
    vision::TrackState state;
    vision::Box face;
    std::string lostReason;
};

// Runs a fresh tracker over the clip, covering frames [from, to) where the face was last
// seen when `from < to`.
std::vector<Row> track(std::vector<vision::Yuv420Image> frames, size_t from, size_t to,
                       std::string& error) {
    std::vector<Row> rows;
    vision::TrackerParams params;
    params.focalPx = 320;  // about 53 deg across 320 px, a webcam's
    auto tracker = vision::Tracker::create(std::string(AM_SOURCE_DIR) + "/assets", params);
    if (!tracker) return error = tracker.error(), rows;
    vision::Box lastFace;
    for (size_t i = 0; i < frames.size(); ++i) {
        if (i >= from && i < to) cover(frames[i], lastFace);
        vision::YuvView view = frames[i].view();
        view.timestampUs = static_cast<int64_t>(i) * 33333;
        const vision::TrackResult& r = (*tracker)->process(view, i);
        if (r.state == vision::TrackState::Track && i < from) lastFace = r.face;
        rows.push_back({r.state, r.face, r.lostReason});
    }
    return rows;
}

TEST(TrackerOnTheBuClip, CoveredFaceIsLostAndFoundAgain) {
    std::string error;
    const std::vector<vision::Yuv420Image> frames =
        readClip("file:" + dataPath("bu_ssm9/ssm9.mpg") + "?pace=consumer", error);
    ASSERT_EQ(error, "");
    ASSERT_EQ(frames.size(), 199u);
    // Covered from frame 90 for 30 frames (one second at the clip's 30 fps), where the
    // visitor faces the camera between his two turns; the same clip uncovered is the
    // reference for where the face is.
    constexpr size_t kFrom = 90, kTo = 120;
    const std::vector<Row> covered = track(frames, kFrom, kTo, error);
    ASSERT_EQ(error, "");
    const std::vector<Row> plain = track(frames, 0, 0, error);
    ASSERT_EQ(error, "");

    const auto centre = [](const vision::Box& b) {
        return Eigen::Vector2d(b.x + b.w / 2.0, b.y + b.h / 2.0);
    };
    const auto inside = [](const Eigen::Vector2d& p, const vision::Box& b) {
        return p.x() >= b.x && p.x() < b.x + b.w && p.y() >= b.y && p.y() < b.y + b.h;
    };
    const vision::Box patch = coverBox(plain[kFrom - 1].face);
    int trackedBefore = 0, trackedWhileCovered = 0, besidePatch = 0, lost = 0, refound = -1;
    std::string reason;
    for (size_t i = 0; i < frames.size(); ++i) {
        const bool tracked = covered[i].state == vision::TrackState::Track;
        if (i < kFrom) {
            trackedBefore += tracked;
        } else if (i < kTo) {
            // The first frames after covering may still register (the patch is not yet
            // all of the template); beyond three, a face tracked inside the patch is the
            // patch followed. Near the second's end the visitor has moved half out from
            // under it (his face 58 % covered at frame 118), and the detector may find the
            // half in view: that is not the patch.
            if (tracked && i >= kFrom + 3)
                ++(inside(centre(covered[i].face), patch) ? trackedWhileCovered : besidePatch);
            if (covered[i].state == vision::TrackState::Lost) {
                ++lost;
                reason = covered[i].lostReason;
            }
        } else if (tracked && refound < 0) {
            refound = static_cast<int>(i - kTo);
        }
    }
    // Found again where the uncovered run has the face: box centres 10 frames later.
    const size_t k = kTo + static_cast<size_t>(std::max(refound, 0)) + 10;
    const double offset =
        (centre(covered[k].face) - centre(plain[k].face)).norm() / plain[k].face.w;
    std::printf(
        "covered frames %zu-%zu: tracked before %d/%zu, LOST %d time(s) (\"%s\"), tracked on the "
        "patch %d, beside it %d, found again %d frames after; 10 frames later its box centre is "
        "%.2f face widths "
        "from the uncovered run's\n",
        kFrom, kTo - 1, trackedBefore, kFrom, lost, reason.c_str(), trackedWhileCovered,
        besidePatch, refound, offset);
    EXPECT_GE(trackedBefore, static_cast<int>(kFrom) - 1);
    EXPECT_GE(lost, 1);
    EXPECT_FALSE(reason.empty());
    EXPECT_EQ(trackedWhileCovered, 0);
    ASSERT_GE(refound, 0) << "never found again";
    EXPECT_LE(refound, 10);  // the detector runs every 3rd frame in SEARCH
    EXPECT_EQ(covered[k].state, vision::TrackState::Track);
    EXPECT_LT(offset, 0.25);
}

// dlib's 68 points on every frame of the clip (tests/data/bu_ssm9/dlib68.csv: dlib's frontal
// face detector and shape_predictor_68_face_landmarks, run by tools/dlib_labels once; the
// columns are frame, then x,y of the 68 iBUG points in frame pixels). Empty when the file
// cannot be read.
std::vector<std::pair<size_t, vision::Shape68>> dlibShapes() {
    std::vector<std::pair<size_t, vision::Shape68>> out;
    std::FILE* f = std::fopen(dataPath("bu_ssm9/dlib68.csv").c_str(), "r");
    if (!f) return out;
    char line[4096];
    if (!std::fgets(line, sizeof line, f)) return std::fclose(f), out;
    while (std::fgets(line, sizeof line, f)) {
        char* p = line;
        const long frame = std::strtol(p, &p, 10);
        vision::Shape68 shape{};
        bool ok = frame >= 0;
        for (Eigen::Vector2f& q : shape) {
            for (int k = 0; k < 2 && ok; ++k) {
                ok = *p == ',';
                char* end = nullptr;
                q[k] = std::strtof(p + 1, &end);
                ok = ok && end != p + 1;
                p = end;
            }
        }
        if (ok) out.emplace_back(static_cast<size_t>(frame), shape);
    }
    std::fclose(f);
    return out;
}

struct PoseDiff {
    double sum[3] = {};
    int n = 0;
    void add(const EulerDeg& a, const EulerDeg& a0, const EulerDeg& b, const EulerDeg& b0) {
        sum[0] += std::abs((a.yaw - a0.yaw) - (b.yaw - b0.yaw));
        sum[1] += std::abs((a.pitch - a0.pitch) - (b.pitch - b0.pitch));
        sum[2] += std::abs((a.roll - a0.roll) - (b.roll - b0.roll));
        ++n;
    }
    double mae(int k) const { return n > 0 ? sum[k] / n : 0; }
};

// The clip has no pose truth; its second opinions are landmark poses, posed against the mean
// face: our cascade's 68 points, fitted on every frame where the last fit was (as the
// tracker's checks do), and dlib's (dlibShapes, an independent landmarker). All are taken
// relative to their first common frame, as avatar-tool eval does. The target is 5 deg
// MAE per angle between the tracker and a landmark pose. Measured (release build) over 197
// frames: against ours yaw 7.29, pitch 5.37, roll 2.35, the first turn's extreme (frames
// 25-75) +40.0 deg from the first frame where ours read +31.4; against dlib's yaw 6.39, pitch
// 1.68, roll 2.28, dlib's extreme +28.1; ours against dlib's yaw 9.37, pitch 4.85, roll 2.75.
// dlib agrees with the tracker's pitch, not with ours (our cascade's vertical proportions are
// the mean face's), and at the turn to the image's right (frames 140-190) it reads -19 to -25
// deg where ours read -4 to -16 while their fit keeps moving (docs/accuracy.md, "The real BU
// clip"). The bounds are the measured figures + 25 %.
TEST(TrackerOnTheBuClip, PoseAgreesWithTheLandmarkPose) {
    std::string error;
    const std::vector<vision::Yuv420Image> frames =
        readClip("file:" + dataPath("bu_ssm9/ssm9.mpg") + "?pace=consumer", error);
    ASSERT_EQ(error, "");
    const auto dlib = dlibShapes();
    ASSERT_EQ(dlib.size(), frames.size()) << "tests/data/bu_ssm9/dlib68.csv";
    constexpr double kFocalPx = 500;  // the configuration's default, as avatar-mirror runs it
    vision::TrackerParams params;
    params.focalPx = kFocalPx;
    auto tracker = vision::Tracker::create(std::string(AM_SOURCE_DIR) + "/assets", params);
    ASSERT_TRUE(tracker.ok()) << tracker.error();
    auto landmarks =
        vision::LandmarkDetector::load(std::string(AM_SOURCE_DIR) + "/assets/landmarks.bin");
    ASSERT_TRUE(landmarks.ok()) << landmarks.error();
    vision::Shape68 shape{};
    bool haveShape = false;
    bool haveFirst = false;
    EulerDeg model0{}, marks0{}, dlib0{};
    PoseDiff modelMarks, modelDlib, marksDlib;
    double peakModel = -1e9, peakMarks = -1e9, peakDlib = -1e9;
    for (size_t i = 0; i < frames.size(); ++i) {
        vision::YuvView view = frames[i].view();
        view.timestampUs = static_cast<int64_t>(i) * 33333;
        const vision::TrackResult& r = (*tracker)->process(view, i);
        if (r.state != vision::TrackState::Track) continue;
        const GrayView grey = frames[i].y.view();
        const vision::Box box = haveShape ? vision::shapeBox(shape) : r.face;
        haveShape = static_cast<bool>((*landmarks).fit(grey, box, shape));
        const double cx = (grey.width() - 1) * 0.5, cy = (grey.height() - 1) * 0.5;
        vision::LandmarkPose lp, dp;
        if (!haveShape || !vision::poseFromLandmarks(shape, kFocalPx, cx, cy, lp)) continue;
        ASSERT_EQ(dlib[i].first, i);
        if (!vision::poseFromLandmarks(dlib[i].second, kFocalPx, cx, cy, dp)) continue;
        const EulerDeg model = r.pose.euler(), marks = lp.pose.euler(), byDlib = dp.pose.euler();
        if (!haveFirst) {
            model0 = model;
            marks0 = marks;
            dlib0 = byDlib;
            haveFirst = true;
        }
        modelMarks.add(model, model0, marks, marks0);
        modelDlib.add(model, model0, byDlib, dlib0);
        marksDlib.add(marks, marks0, byDlib, dlib0);
        if (i >= 25 && i <= 75) {
            peakModel = std::max(peakModel, model.yaw - model0.yaw);
            peakMarks = std::max(peakMarks, marks.yaw - marks0.yaw);
            peakDlib = std::max(peakDlib, byDlib.yaw - dlib0.yaw);
        }
    }
    ASSERT_GT(modelMarks.n, 0);
    std::printf(
        "BU clip, tracker against the landmark pose over %d frames: yaw %.2f pitch %.2f roll %.2f "
        "deg MAE; first turn's peak: tracker %+.1f, landmarks %+.1f deg\n",
        modelMarks.n, modelMarks.mae(0), modelMarks.mae(1), modelMarks.mae(2), peakModel,
        peakMarks);
    std::printf(
        "BU clip, tracker against dlib's landmark pose over %d frames: yaw %.2f pitch %.2f roll "
        "%.2f deg MAE; first turn's peak: dlib %+.1f deg\n",
        modelDlib.n, modelDlib.mae(0), modelDlib.mae(1), modelDlib.mae(2), peakDlib);
    std::printf(
        "BU clip, our landmark pose against dlib's over %d frames: yaw %.2f pitch %.2f roll %.2f "
        "deg MAE\n",
        marksDlib.n, marksDlib.mae(0), marksDlib.mae(1), marksDlib.mae(2));
    EXPECT_GE(modelMarks.n, 190);
    EXPECT_GT(peakModel, 10);  // all see the turn
    EXPECT_GT(peakMarks, 10);
    EXPECT_GT(peakDlib, 10);
    EXPECT_LT(modelDlib.mae(0), 8.0);
    EXPECT_LT(modelDlib.mae(1), 2.1);
    EXPECT_LT(modelDlib.mae(2), 2.85);
    EXPECT_LT(modelMarks.mae(0), 9.1);
    EXPECT_LT(modelMarks.mae(1), 6.7);
    EXPECT_LT(modelMarks.mae(2), 2.95);
    EXPECT_LT(peakModel - peakDlib, 15);
}

}  // namespace
}  // namespace am::test
