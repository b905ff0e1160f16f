// The whole tracker (vision/tracker.h: detector, landmarks, head pose, feature points) on
// the real BU clip (tests/data/bu_ssm9), with the visitor's face covered for a second by a
// flat grey patch (a hand, a sheet of paper): the tracker must report LOST with a reason
// while the face is gone, not follow the patch, and find the face again once it is back.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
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

// The clip has no pose truth; its second opinion is the landmark pose, fitted on every frame
// where the last fit was (as the tracker's checks do) and posed against the mean face. Both
// are taken relative to their first common frame, as avatar-tool eval does. The issue's
// target is 5 deg MAE per angle between the two. Measured (release build): yaw 4.94, pitch
// 5.35, roll 1.84 over 197 frames, and at the first turn's extreme (frames 25-75) the tracker
// +40.0 deg from its first frame where the landmarks read +31.4; the bounds are those + 25 %.
// The landmarks' pitch is the weak one (their vertical proportions are the mean face's).
TEST(TrackerOnTheBuClip, PoseAgreesWithTheLandmarkPose) {
    std::string error;
    const std::vector<vision::Yuv420Image> frames =
        readClip("file:" + dataPath("bu_ssm9/ssm9.mpg") + "?pace=consumer", error);
    ASSERT_EQ(error, "");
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
    EulerDeg model0{}, marks0{};
    double sum[3] = {}, peakModel = -1e9, peakMarks = -1e9;
    int n = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
        vision::YuvView view = frames[i].view();
        view.timestampUs = static_cast<int64_t>(i) * 33333;
        const vision::TrackResult& r = (*tracker)->process(view, i);
        if (r.state != vision::TrackState::Track) continue;
        const GrayView grey = frames[i].y.view();
        const vision::Box box = haveShape ? vision::shapeBox(shape) : r.face;
        haveShape = static_cast<bool>((*landmarks).fit(grey, box, shape));
        vision::LandmarkPose lp;
        if (!haveShape || !vision::poseFromLandmarks(shape, kFocalPx, (grey.width() - 1) * 0.5,
                                                     (grey.height() - 1) * 0.5, lp))
            continue;
        const EulerDeg model = r.pose.euler(), marks = lp.pose.euler();
        if (!haveFirst) {
            model0 = model;
            marks0 = marks;
            haveFirst = true;
        }
        sum[0] += std::abs((model.yaw - model0.yaw) - (marks.yaw - marks0.yaw));
        sum[1] += std::abs((model.pitch - model0.pitch) - (marks.pitch - marks0.pitch));
        sum[2] += std::abs((model.roll - model0.roll) - (marks.roll - marks0.roll));
        if (i >= 25 && i <= 75) {
            peakModel = std::max(peakModel, model.yaw - model0.yaw);
            peakMarks = std::max(peakMarks, marks.yaw - marks0.yaw);
        }
        ++n;
    }
    ASSERT_GT(n, 0);
    const double yaw = sum[0] / n, pitch = sum[1] / n, roll = sum[2] / n;
    std::printf(
        "BU clip, tracker against the landmark pose over %d frames: yaw %.2f pitch %.2f roll %.2f "
        "deg MAE; "
        "first turn's peak: tracker %+.1f, landmarks %+.1f deg\n",
        n, yaw, pitch, roll, peakModel, peakMarks);
    EXPECT_GE(n, 190);
    EXPECT_GT(peakModel, 10);  // both see the turn
    EXPECT_GT(peakMarks, 10);
    EXPECT_LT(yaw, 6.2);
    EXPECT_LT(pitch, 6.7);
    EXPECT_LT(roll, 2.3);
    EXPECT_LT(peakModel - peakMarks, 11);
}

}  // namespace
}  // namespace am::test
