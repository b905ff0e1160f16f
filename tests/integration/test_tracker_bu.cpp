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

#include "hal/camera.h"
#include "test_data.h"
#include "vision/skin.h"
#include "vision/tracker.h"

namespace am::test {
namespace {

// Every frame of the clip as I420 images.
std::vector<vision::Yuv420Image> readClip(const std::string& uri, std::string& error) {
    std::vector<vision::Yuv420Image> frames;
    auto cam = hal::openCamera(uri, hal::CameraConfig{});
    if (!cam) return error = cam.error(), frames;
    if (auto s = (*cam)->start(); !s) return error = s.error(), frames;
    for (;;) {
        FrameRef f;
        const hal::CaptureStatus st = (*cam)->capture(f, 5000);
        if (st == hal::CaptureStatus::EndOfStream) break;
        if (st != hal::CaptureStatus::Ok) return error = (*cam)->error(), frames;
        if (f->format != PixelFormat::I420) return error = "not I420", frames;
        vision::Yuv420Image img;
        GrayImage* planes[3] = {&img.y, &img.u, &img.v};
        for (int p = 0; p < 3; ++p) {
            const int w = p == 0 ? f->width : (f->width + 1) / 2, h = p == 0 ? f->height : (f->height + 1) / 2;
            *planes[p] = GrayImage(w, h);
            for (int y = 0; y < h; ++y)
                std::memcpy(planes[p]->row(y), f->planes[static_cast<size_t>(p)].data + y * f->planes[static_cast<size_t>(p)].stride,
                            static_cast<size_t>(w));
        }
        frames.push_back(std::move(img));
    }
    (*cam)->stop();
    return frames;
}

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
std::vector<Row> track(std::vector<vision::Yuv420Image> frames, size_t from, size_t to, std::string& error) {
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

    const auto centre = [](const vision::Box& b) { return Eigen::Vector2d(b.x + b.w / 2.0, b.y + b.h / 2.0); };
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
            if (tracked && i >= kFrom + 3) ++(inside(centre(covered[i].face), patch) ? trackedWhileCovered : besidePatch);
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
    const double offset = (centre(covered[k].face) - centre(plain[k].face)).norm() / plain[k].face.w;
    std::printf("covered frames %zu-%zu: tracked before %d/%zu, LOST %d time(s) (\"%s\"), tracked on the "
                "patch %d, beside it %d, found again %d frames after; 10 frames later its box centre is %.2f face widths "
                "from the uncovered run's\n",
                kFrom, kTo - 1, trackedBefore, kFrom, lost, reason.c_str(), trackedWhileCovered, besidePatch,
                refound, offset);
    EXPECT_GE(trackedBefore, static_cast<int>(kFrom) - 1);
    EXPECT_GE(lost, 1);
    EXPECT_FALSE(reason.empty());
    EXPECT_EQ(trackedWhileCovered, 0);
    ASSERT_GE(refound, 0) << "never found again";
    EXPECT_LE(refound, 10);  // the detector runs every 3rd frame in SEARCH
    EXPECT_EQ(covered[k].state, vision::TrackState::Track);
    EXPECT_LT(offset, 0.25);
}

}  // namespace
}  // namespace am::test
