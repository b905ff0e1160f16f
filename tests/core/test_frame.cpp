// Frames: plane layout per format, release to the owner when the last user is done, and
// the colour conversions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "core/frame.h"
#include "core/image_io.h"

namespace am {
namespace {

struct CountingOwner final : FrameOwner {
    int recycled = 0;
    Frame* last = nullptr;
    void recycle(Frame& frame) override {
        ++recycled;
        last = &frame;
    }
};

TEST(Frame, LastReferenceHandsTheBufferBack) {
    CountingOwner owner;
    Frame frame;
    frame.setOwner(&owner);
    {
        FrameRef a(&frame);
        FrameRef b = a;  // the tracker
        FrameRef c = b;  // the renderer
        a.reset();
        b.reset();
        EXPECT_EQ(owner.recycled, 0) << "the renderer still holds it";
        FrameRef d = std::move(c);
        EXPECT_FALSE(c);
        EXPECT_EQ(owner.recycled, 0);
    }
    EXPECT_EQ(owner.recycled, 1);
    EXPECT_EQ(owner.last, &frame);
    {
        FrameRef again(&frame);  // the slot is reused by its camera
    }
    EXPECT_EQ(owner.recycled, 2);
}

TEST(Frame, PlaneLayoutsCoverTheBufferExactly) {
    for (PixelFormat format :
         {PixelFormat::I420, PixelFormat::NV12, PixelFormat::YUYV, PixelFormat::RGB24}) {
        for (auto [w, h] : {std::pair{640, 480}, std::pair{17, 9}}) {
            std::vector<uint8_t> memory(frameBytes(format, w, h));
            Frame f;
            layoutPlanes(f, format, w, h, memory.data());
            size_t total = 0;
            for (int i = 0; i < f.planeCount; ++i) total += f.planes[i].size;
            EXPECT_EQ(total, memory.size()) << toString(format) << " " << w << "x" << h;
            const Plane& last = f.planes[f.planeCount - 1];
            EXPECT_EQ(last.data + last.size, memory.data() + memory.size());
            EXPECT_EQ(f.luma().empty(),
                      format == PixelFormat::YUYV || format == PixelFormat::RGB24);
        }
    }
}

// The same picture in the three formats gives the same luma and nearly the same RGB.
TEST(Frame, FormatsConvertConsistently) {
    const int w = 64, h = 48;
    RgbImage rgb;
    rgb.width = w;
    rgb.height = h;
    rgb.pixels.resize(w * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            rgb.row(y)[3 * x] = static_cast<uint8_t>(40 + 3 * x);
            rgb.row(y)[3 * x + 1] = static_cast<uint8_t>(60 + 2 * y);
            rgb.row(y)[3 * x + 2] = static_cast<uint8_t>(200 - x - y);
        }
    std::vector<uint8_t> i420Mem(frameBytes(PixelFormat::I420, w, h));
    Frame i420;
    layoutPlanes(i420, PixelFormat::I420, w, h, i420Mem.data());
    rgbToI420(rgb, i420);

    // NV12 and YUYV built from the I420 planes.
    std::vector<uint8_t> nv12Mem(frameBytes(PixelFormat::NV12, w, h));
    Frame nv12;
    layoutPlanes(nv12, PixelFormat::NV12, w, h, nv12Mem.data());
    std::vector<uint8_t> yuyvMem(frameBytes(PixelFormat::YUYV, w, h));
    Frame yuyv;
    layoutPlanes(yuyv, PixelFormat::YUYV, w, h, yuyvMem.data());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const uint8_t Y = i420.planes[0].data[y * w + x];
            const uint8_t U = i420.planes[1].data[(y / 2) * (w / 2) + x / 2];
            const uint8_t V = i420.planes[2].data[(y / 2) * (w / 2) + x / 2];
            nv12.planes[0].data[y * w + x] = Y;
            nv12.planes[1].data[(y / 2) * w + (x / 2) * 2] = U;
            nv12.planes[1].data[(y / 2) * w + (x / 2) * 2 + 1] = V;
            uint8_t* p = yuyv.planes[0].data + y * yuyv.planes[0].stride + (x / 2) * 4;
            p[(x % 2) * 2] = Y;
            p[1] = U;
            p[3] = V;
        }
    RgbImage a, b, c;
    frameToRgb(i420, a);
    frameToRgb(nv12, b);
    frameToRgb(yuyv, c);
    EXPECT_GT(psnr(a, rgb), 30.0) << "I420 round trip";
    EXPECT_GT(psnr(a, b), 50.0);
    EXPECT_GT(psnr(a, c), 40.0);  // YUYV keeps chroma only horizontally halved

    GrayImage la, lc;
    extractLuma(i420, la);
    extractLuma(yuyv, lc);
    EXPECT_TRUE(std::isinf(psnr(la.view(), lc.view())));

    // An RGB24 frame (what vimc gives) holds the picture itself; its luma is the same
    // limited-range BT.601 Y that the YUV conversion makes, to rounding.
    std::vector<uint8_t> rgbMem(frameBytes(PixelFormat::RGB24, w, h));
    Frame rgbFrame;
    layoutPlanes(rgbFrame, PixelFormat::RGB24, w, h, rgbMem.data());
    std::copy(rgb.pixels.begin(), rgb.pixels.end(), rgbMem.begin());
    RgbImage d;
    frameToRgb(rgbFrame, d);
    EXPECT_TRUE(std::isinf(psnr(d, rgb)));
    GrayImage ld;
    extractLuma(rgbFrame, ld);
    int worst = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            worst = std::max(worst, std::abs(ld.view().row(y)[x] - la.view().row(y)[x]));
    EXPECT_LE(worst, 1);
}

}  // namespace
}  // namespace am
