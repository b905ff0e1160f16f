// A new visitor takes over (TrackerParams::takeoverCheckMs): the whole tracker on a composed
// kiosk picture, 640x480 over a still grey wall with sensor noise. The left half holds the
// savage clip at half size (a visitor turning and nodding, face about 90 px wide); from 1.5 s
// on, the salley clip (another visitor, turning too) comes in on the right, either nearer
// (at full size, face about 150 px) or farther (at half size, about 75 px). A nearer newcomer
// who stays must become the tracked face after about a second, once, and be counted as a
// new visitor; a farther one, or a nearer one who passes in half a second, must not take the
// mirror from the visitor it follows. In grey frames (a mono or IR camera) the two visitors
// change places: salley on the left, savage the newcomer (docs/accuracy.md, "A grey camera's
// newcomer": salley's grey detection windows come inside her face, and their fits are
// narrower than the takeover's size ratio).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "clip_frames.h"
#include "test_data.h"
#include "vision/skin.h"
#include "vision/tracker.h"

namespace am::test {
namespace {

using vision::Box;
using vision::Yuv420Image;

constexpr int kW = 640, kH = 480;
constexpr int64_t kFrameUs = 33'333;
constexpr int kArrives = 45;  // the newcomer's first frame (1.5 s)

// Averages 2x2 blocks of `src` into `dst` at (ox, oy).
void pasteHalf(const GrayImage& src, GrayImage& dst, int ox, int oy) {
    for (int y = 0; y + 1 < src.height() && oy + y / 2 < dst.height(); y += 2)
        for (int x = 0; x + 1 < src.width() && ox + x / 2 < dst.width(); x += 2) {
            const int sum = src(x, y) + src(x + 1, y) + src(x, y + 1) + src(x + 1, y + 1);
            dst(ox + x / 2, oy + y / 2) = static_cast<uint8_t>((sum + 2) / 4);
        }
}

// Copies [x0, x0 + w) x [y0, y0 + h) of src (even coordinates) to (ox, oy) of dst.
void pasteRegion(const Yuv420Image& src, int x0, int y0, int w, int h, Yuv420Image& dst, int ox,
                 int oy) {
    for (int y = 0; y < h; ++y) std::copy_n(src.y.row(y0 + y) + x0, w, dst.y.row(oy + y) + ox);
    for (int y = 0; y < h / 2; ++y) {
        std::copy_n(src.u.row(y0 / 2 + y) + x0 / 2, w / 2, dst.u.row(oy / 2 + y) + ox / 2);
        std::copy_n(src.v.row(y0 / 2 + y) + x0 / 2, w / 2, dst.v.row(oy / 2 + y) + ox / 2);
    }
}

struct TrackRun {
    int takeovers = 0, takeoverFrame = -1;
    std::vector<vision::TrackResult> results;
};

class Takeover : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        std::string error;
        first_ = new std::vector<Yuv420Image>(readClip(
            "file:" + dataPath("independent_clips/savage.mp4") + "?pace=consumer", error, 150));
        ASSERT_EQ(error, "");
        ASSERT_EQ(first_->size(), 150u);
        second_ = new std::vector<Yuv420Image>(readClip(
            "file:" + dataPath("independent_clips/salley.mp4") + "?pace=consumer", error, 150));
        ASSERT_EQ(error, "");
        ASSERT_EQ(second_->size(), 150u);
    }
    static void TearDownTestSuite() {
        delete first_;
        delete second_;
        first_ = second_ = nullptr;
    }

    // The tracker over the composed clip; the newcomer nearer (full size) or farther (half
    // size) at frames [kArrives, leaves); grey: without colour, as a mono or IR camera gives,
    // salley's clip on the left and savage's the newcomer.
    TrackRun track(bool nearer, int leaves, bool grey = false) {
        vision::TrackerParams params;
        params.focalPx = 300;  // the clips' 600 px at half size (the nearer one is off by 2)
        auto tracker = vision::Tracker::create(std::string(AM_SOURCE_DIR) + "/assets", params);
        EXPECT_TRUE(tracker.ok()) << tracker.error();
        TrackRun run;
        if (!tracker.ok()) return run;
        std::mt19937 rng(3);
        std::uniform_int_distribution<int> noise(-3, 3);
        Yuv420Image frame;
        frame.y = GrayImage(kW, kH);
        frame.u = GrayImage(kW / 2, kH / 2);
        frame.v = GrayImage(kW / 2, kH / 2);
        for (size_t i = 0; i < first_->size(); ++i) {
            for (int y = 0; y < kH; ++y)
                for (int x = 0; x < kW; ++x) frame.y(x, y) = static_cast<uint8_t>(120 + noise(rng));
            frame.u.fill(128);
            frame.v.fill(128);
            const std::vector<Yuv420Image>& left = grey ? *second_ : *first_;
            const std::vector<Yuv420Image>& right = grey ? *first_ : *second_;
            const Yuv420Image& src = left[i];
            pasteHalf(src.y, frame.y, 0, 120);
            pasteHalf(src.u, frame.u, 0, 60);
            pasteHalf(src.v, frame.v, 0, 60);
            const int k = static_cast<int>(i) - kArrives;
            if (k >= 0 && static_cast<int>(i) < leaves) {
                const Yuv420Image& other = right[static_cast<size_t>(k)];
                if (nearer) {
                    pasteRegion(other, 160, 40, 320, 400, frame, 320, 40);
                } else {
                    pasteHalf(other.y, frame.y, 320, 120);
                    pasteHalf(other.u, frame.u, 160, 60);
                    pasteHalf(other.v, frame.v, 160, 60);
                }
            }
            if (grey) {
                frame.u.fill(128);
                frame.v.fill(128);
            }
            vision::YuvView view = frame.view();
            view.timestampUs = static_cast<int64_t>(i) * kFrameUs;
            const vision::TrackResult& r = (*tracker)->process(view, i);
            if (r.newVisitor) {
                ++run.takeovers;
                if (run.takeoverFrame < 0) run.takeoverFrame = static_cast<int>(i);
            }
            run.results.push_back(r);
        }
        return run;
    }

    static bool onTheLeft(const vision::TrackResult& r) {
        return r.state == vision::TrackState::Track && r.face.x + r.face.w / 2 < 320;
    }
    static bool onTheNewcomer(const vision::TrackResult& r) {
        return r.state == vision::TrackState::Track && r.face.x + r.face.w / 2 >= 320;
    }

    static std::vector<Yuv420Image>*first_, *second_;
};
std::vector<Yuv420Image>* Takeover::first_ = nullptr;
std::vector<Yuv420Image>* Takeover::second_ = nullptr;

class TakeoverIn : public Takeover, public ::testing::WithParamInterface<bool> {};

TEST_P(TakeoverIn, ANearerVisitorTakesOverAfterASecond) {
    const TrackRun run = track(true, 1000, GetParam());
    int leftBefore = 0, onNewcomerAfter = 0;
    for (int i = 10; i < kArrives; ++i)
        leftBefore += onTheLeft(run.results[static_cast<size_t>(i)]);
    const int settled = kArrives + 45;  // 1.5 s after the newcomer came
    for (size_t i = settled; i < run.results.size(); ++i)
        onNewcomerAfter += onTheNewcomer(run.results[i]);
    std::printf(
        "takeovers %d, at frame %d (%.2f s after the newcomer came); the first visitor "
        "tracked in %d of frames 10..%d, the newcomer in %d of frames %d..%zu\n",
        run.takeovers, run.takeoverFrame, (run.takeoverFrame - kArrives) * kFrameUs * 1e-6,
        leftBefore, kArrives - 1, onNewcomerAfter, settled, run.results.size() - 1);
    EXPECT_EQ(leftBefore, kArrives - 10) << "the first visitor was not tracked before";
    ASSERT_EQ(run.takeovers, 1);
    EXPECT_GE(run.takeoverFrame, kArrives + 30) << "before a second had passed";
    EXPECT_LE(run.takeoverFrame, kArrives + 45) << "more than 1.5 s";
    EXPECT_TRUE(onTheNewcomer(run.results[static_cast<size_t>(run.takeoverFrame)]));
    EXPECT_GE(onNewcomerAfter, static_cast<int>(run.results.size() - settled) * 9 / 10);
}

// A grey camera's newcomer is seen where the video moves (the tracked frames keep the motion
// map), as a colour camera's is seen by its skin.
INSTANTIATE_TEST_SUITE_P(ColourAndGrey, TakeoverIn, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) {
                             return std::string(i.param ? "GreyFrames" : "ColourFrames");
                         });

TEST_F(Takeover, AFartherOrABriefNewcomerDoesNot) {
    for (const auto& [nearer, leaves] : {std::pair{false, 1000}, std::pair{true, kArrives + 15}}) {
        const TrackRun run = track(nearer, leaves);
        int left = 0;
        for (size_t i = 10; i < run.results.size(); ++i) left += onTheLeft(run.results[i]);
        const char* who = nearer ? "nearer, for half a second" : "farther";
        std::printf(
            "newcomer %s: takeovers %d, the first visitor tracked in %d of frames 10..%zu\n", who,
            run.takeovers, left, run.results.size() - 1);
        EXPECT_EQ(run.takeovers, 0) << who;
        EXPECT_GE(left, static_cast<int>(run.results.size() - 10) * 9 / 10) << who;
    }
}

}  // namespace
}  // namespace am::test
