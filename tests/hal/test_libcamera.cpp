// The libcamera camera on this machine, which has no camera: start() fails with one line
// (the process's one CameraManager starts and finds nothing), twice in a row (the manager
// is shared, never two at once), and URIs are checked. The plane layout of camera buffers
// (one dma-buf for all planes, or one per plane) is checked without a camera.
#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

#include "hal/camera.h"
#include "libcamera/frame_layout.h"
#include "recorded/mirror_process.h"

namespace am::hal {
namespace {

TEST(LibcameraDevice, NoCameraFailsWithOneLine) {
    auto cam = openCamera("libcamera", CameraConfig{});
    ASSERT_TRUE(cam.ok()) << cam.error();
    const Status st = (*cam)->start();
    if (st.ok()) GTEST_SKIP() << "this machine has a camera: " << (*cam)->info().name;
    EXPECT_EQ(st.error(),
              "camera libcamera: no camera found (is it connected and enabled? the user needs "
              "group 'video')");
    // A second camera object while the first still holds the manager: no second manager
    // (libcamera would abort), the same answer.
    auto other = openCamera("libcamera:/base/soc/i2c0mux/i2c@1/imx708@1a", CameraConfig{});
    ASSERT_TRUE(other.ok());
    EXPECT_EQ((*other)->start().error(),
              "camera libcamera:/base/soc/i2c0mux/i2c@1/imx708@1a: no camera found (is it "
              "connected and enabled? the user needs group 'video')");
    // And after both are gone, a new manager can start again.
    cam->reset();
    other->reset();
    auto again = openCamera("libcamera", CameraConfig{});
    EXPECT_FALSE((*again)->start().ok());
}

TEST(LibcameraDevice, ProcessExitsWithOneLineWithoutACamera) {
    if (!proc::mirrorBuilt()) GTEST_SKIP() << "avatar-mirror is not built";
    const auto run = proc::runMirror("--camera libcamera --display none --button none --frames 1");
    if (run.exitCode == 0) GTEST_SKIP() << "this machine has a camera";
    EXPECT_EQ(proc::ownLines(run.output),
              "avatar-mirror: error: camera libcamera: no camera found (is it connected and "
              "enabled? the user needs group 'video')\n");
}

TEST(LibcameraDevice, CaptureBeforeStartIsAnError) {
    auto cam = openCamera("libcamera", CameraConfig{});
    ASSERT_TRUE(cam.ok());
    FrameRef f;
    EXPECT_EQ((*cam)->capture(f, 0), CaptureStatus::Error);
    EXPECT_EQ((*cam)->error(), "camera libcamera: not started");
}

TEST(LibcameraDevice, UriIsChecked) {
    EXPECT_EQ(openCamera("libcamera:?rotation=90", CameraConfig{}).error(),
              "camera libcamera:?rotation=90: rotation must be 0 or 180");
    EXPECT_EQ(openCamera("libcamera:?format=bgr", CameraConfig{}).error(),
              "camera libcamera:?format=bgr: format='bgr' is not one of auto, yuv420, nv12, rgb");
    EXPECT_EQ(openCamera("libcamera:?flip=1", CameraConfig{}).error(),
              "camera: URI 'libcamera:?flip=1': unknown parameter 'flip' (known: format, "
              "rotation, hflip)");
    EXPECT_TRUE(openCamera("libcamera:?rotation=180&hflip=true&format=nv12", CameraConfig{}));
    EXPECT_TRUE(openCamera("libcamera:?format=rgb", CameraConfig{}));
}

TEST(LibcameraLayout, Yuv420InOneDmaBufWithPaddedRows) {
    // The Pi ISP at 640x480: stride 640 is already aligned; use 704 to see the padding.
    std::vector<uint8_t> buf(704 * 480 * 3 / 2);
    PlaneSpan span{buf.data(), buf.size()};
    Frame f;
    ASSERT_TRUE(layoutCameraFrame(f, PixelFormat::I420, 640, 480, 704, &span, 1));
    EXPECT_EQ(f.planeCount, 3);
    EXPECT_EQ(f.planes[0].stride, 704);
    EXPECT_EQ(f.planes[1].data, buf.data() + 704 * 480);
    EXPECT_EQ(f.planes[1].stride, 352);
    EXPECT_EQ(f.planes[2].data, buf.data() + 704 * 480 + 352 * 240);
    EXPECT_EQ(f.luma().width(), 640);
}

TEST(LibcameraLayout, Nv12WithOnePlanePerSpan) {
    std::vector<uint8_t> y(1536 * 1080), uv(1536 * 540);
    PlaneSpan spans[2] = {{y.data(), y.size()}, {uv.data(), uv.size()}};
    Frame f;
    ASSERT_TRUE(layoutCameraFrame(f, PixelFormat::NV12, 1440, 1080, 1536, spans, 2));
    EXPECT_EQ(f.planeCount, 2);
    EXPECT_EQ(f.planes[1].data, uv.data());
    EXPECT_EQ(f.planes[1].stride, 1536);
}

TEST(LibcameraLayout, Rgb24FromVimcInOneBuffer) {
    // vimc's BGR888 (R, G, B in memory) at 640x480, rows padded to 1936 bytes.
    std::vector<uint8_t> buf(1936 * 480);
    PlaneSpan span{buf.data(), buf.size()};
    Frame f;
    ASSERT_TRUE(layoutCameraFrame(f, PixelFormat::RGB24, 640, 480, 1936, &span, 1));
    EXPECT_EQ(f.planeCount, 1);
    EXPECT_EQ(f.planes[0].data, buf.data());  // in place: no copy
    EXPECT_EQ(f.planes[0].stride, 1936);
    EXPECT_FALSE(layoutCameraFrame(f, PixelFormat::RGB24, 640, 480, 1280, &span, 1));  // < 3 w
}

TEST(LibcameraLayout, TooSmallBufferIsRefused) {
    std::vector<uint8_t> buf(640 * 480);  // luma only
    PlaneSpan span{buf.data(), buf.size()};
    Frame f;
    EXPECT_FALSE(layoutCameraFrame(f, PixelFormat::I420, 640, 480, 640, &span, 1));
    EXPECT_FALSE(
        layoutCameraFrame(f, PixelFormat::NV12, 640, 480, 320, &span, 1));  // stride < width
}

}  // namespace
}  // namespace am::hal
