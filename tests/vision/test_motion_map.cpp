// The motion map (vision/src/motion_map.h), a grey video's region prior in SEARCH: a still picture
// with sensor noise does not move, a textured patch that moves 2 px a frame does, and nothing
// beside it; a gap in time or a new frame size starts the map again; once it has held a
// frame it does not allocate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>

#include "alloc_counter.h"
#include "motion_map.h"

namespace am::vision {
namespace {

constexpr int kW = 320, kH = 240, kCell = 4;
constexpr int64_t kFrameUs = 33'333;

// A fixed random texture (blurred by 2x2 so that it is not pure pixel noise), with `noise`
// grey levels of fresh uniform noise a frame, and a 60x60 patch of another texture at (px, py).
class Scene {
public:
    Scene() : rng_(7) {
        std::uniform_int_distribution<int> level(40, 200);
        background_.resize(kW, kH);
        patch_.resize(60, 60);
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) background_(x, y) = static_cast<uint8_t>(level(rng_));
        for (int y = 0; y < 60; ++y)
            for (int x = 0; x < 60; ++x) patch_(x, y) = static_cast<uint8_t>(level(rng_));
    }

    const GrayImage& frame(int noise, int px = -1, int py = -1) {
        std::uniform_int_distribution<int> jitter(-noise, noise);
        out_.resize(kW, kH);
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) {
                const bool inPatch = px >= 0 && x >= px && x < px + 60 && y >= py && y < py + 60;
                const int v = (inPatch ? patch_(x - px, y - py) : background_(x, y)) + jitter(rng_);
                out_(x, y) = static_cast<uint8_t>(std::clamp(v, 0, 255));
            }
        return out_;
    }

private:
    std::mt19937 rng_;
    GrayImage background_, patch_, out_;
};

// Moving cells of `map` whose corner lies inside [x0, x1) x [y0, y1) (frame pixels), moving
// cells outside it, and the cells inside it.
struct Counts {
    int inside = 0, outside = 0, cells = 0;
};
Counts movingInside(const MotionMap& map, int x0, int y0, int x1, int y1) {
    const GrayImage& m = map.mask();
    Counts c;
    for (int y = 0; y < m.height(); ++y)
        for (int x = 0; x < m.width(); ++x) {
            const int fx = x * map.cell(), fy = y * map.cell();
            const bool in = fx >= x0 && fx < x1 && fy >= y0 && fy < y1;
            c.cells += in;
            if (m(x, y)) (in ? c.inside : c.outside) += 1;
        }
    return c;
}

TEST(MotionMap, AStillNoisyPictureDoesNotMove) {
    Scene scene;
    MotionMap map;
    for (int i = 0; i < 30; ++i) map.update(scene.frame(6).view(), kCell, i * kFrameUs);
    ASSERT_TRUE(map.ready());
    EXPECT_EQ(map.mask().width(), kW / kCell);
    EXPECT_EQ(map.mask().height(), kH / kCell);
    const Counts c = movingInside(map, 0, 0, kW, kH);
    EXPECT_EQ(c.inside + c.outside, 0) << "6 grey levels of noise read as motion";
}

TEST(MotionMap, AMovingPatchMovesAndNothingBesideIt) {
    Scene scene;
    MotionMap map;
    int px = 100;
    for (int i = 0; i < 8; ++i, px += 2)
        map.update(scene.frame(6, px, 90).view(), kCell, i * kFrameUs);
    ASSERT_TRUE(map.ready());
    // The patch swept x 100..174 over the eight frames (and the cells it touched).
    const Counts c = movingInside(map, 100 - kCell, 90 - kCell, 174 + kCell, 150 + kCell);
    std::printf("moving cells: %d of the %d around the patch's path, %d elsewhere\n", c.inside,
                c.cells, c.outside);
    EXPECT_GE(c.inside, c.cells * 3 / 4) << "a textured patch moving 2 px a frame";
    EXPECT_EQ(c.outside, 0);
}

TEST(MotionMap, AGapInTimeOrANewSizeStartsAgain) {
    Scene scene;
    MotionMap map;
    for (int i = 0; i < 5; ++i)
        map.update(scene.frame(2, 100 + 2 * i, 90).view(), kCell, i * kFrameUs);
    ASSERT_TRUE(map.ready());
    ASSERT_EQ(map.framesCompared(), 4);
    // The tracker held the face for a while: the last frame is 0.3 s old.
    map.update(scene.frame(2).view(), kCell, 4 * kFrameUs + 300'000);
    EXPECT_FALSE(map.ready());
    EXPECT_EQ(map.framesCompared(), 0);
    const Counts c = movingInside(map, 0, 0, kW, kH);
    EXPECT_EQ(c.inside + c.outside, 0) << "the old frame was compared with the new one";
    // A frame of another size, and a clock that goes back.
    map.update(scene.frame(2).view(), kCell, 4 * kFrameUs + 333'333);
    EXPECT_EQ(map.framesCompared(), 1);
    map.update(scene.frame(2).view(), 2 * kCell, 4 * kFrameUs + 366'666);
    EXPECT_EQ(map.framesCompared(), 0);
    map.update(scene.frame(2).view(), 2 * kCell, 0);
    EXPECT_EQ(map.framesCompared(), 0);
    // An image smaller than one cell gives an empty map, not a crash.
    GrayImage tiny(3, 3);
    tiny.fill(0);
    map.update(tiny.view(), kCell, 0);
    EXPECT_FALSE(map.ready());
}

TEST(MotionMap, DoesNotAllocateOnceItHoldsAFrame) {
    Scene scene;
    MotionMap map;
    map.update(scene.frame(2).view(), kCell, 0);
    const GrayImage& next = scene.frame(2, 50, 50);
    const long before = test::allocations();
    for (int i = 1; i < 10; ++i) map.update(next.view(), kCell, i * kFrameUs);
    EXPECT_EQ(test::allocations() - before, 0);
}

}  // namespace
}  // namespace am::vision
