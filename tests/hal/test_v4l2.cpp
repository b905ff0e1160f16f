// V4L2 camera against recorded device answers (tests/hal/recorded/v4l2_devices.h) through
// the V4l2Io seam: format negotiation, frame interval, buffer cycling, frames held across
// stop(), disconnects, MJPEG decode, and the one-line errors. The last tests run the real
// backend on this machine's (absent) devices.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/stat.h>
#include <turbojpeg.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "hal/camera.h"
#include "recorded/mirror_process.h"
#include "recorded/v4l2_devices.h"
#include "v4l2/v4l2_camera.h"

namespace am::hal {
namespace {

constexpr int kFd = 42;
constexpr uint32_t kOffsetStep = 1u << 20;

// A V4L2 device answering from a recorded description. Frames are produced whenever a
// buffer is queued and `framesLeft` allows; poll() never sleeps.
class FakeV4l2 final : public V4l2Io {
public:
    explicit FakeV4l2(recorded::Device device) : dev(std::move(device)) {}

    recorded::Device dev;
    int openError = 0;
    int queryCapError = 0;
    uint32_t grantBuffers = 32;  // REQBUFS answers min(asked, this)
    long framesLeft = 1000000;
    bool disconnected = false;
    std::vector<uint8_t> jpeg;  // payload of each MJPEG frame
    uint32_t extraFlags = 0;    // ORed into every dequeued buffer's flags

    std::recursive_mutex mutex;  // the camera calls from its capture and release threads

    // What happened.
    std::vector<unsigned long> calls;
    int opens = 0;
    int closes = 0;
    int mapped = 0;  // live mappings
    bool streaming = false;
    v4l2_fract timePerFrame{1, 30};
    uint32_t sequence = 0;
    v4l2_pix_format current{};
    std::vector<std::vector<uint8_t>> buffers;
    std::deque<uint32_t> incoming;

    int open(const char*, int) override {
        if (openError) return -openError;
        ++opens;
        return kFd;
    }
    void close(int) override { ++closes; }
    void* mmap(int, size_t length, off_t offset, int* error) override {
        const size_t index = static_cast<size_t>(offset) / kOffsetStep;
        if (index >= buffers.size() || length > buffers[index].size()) {
            *error = EINVAL;
            return nullptr;
        }
        ++mapped;
        return buffers[index].data();
    }
    void munmap(void*, size_t) override { --mapped; }
    int poll(int, short, int, short* revents) override {
        std::lock_guard lock(mutex);
        if (disconnected) {
            *revents = POLLERR | POLLHUP;
            return 1;
        }
        if (streaming && !incoming.empty() && framesLeft > 0) {
            *revents = POLLIN;
            return 1;
        }
        return 0;
    }

    const recorded::Format* find(uint32_t fourcc) const {
        for (const auto& f : dev.formats)
            if (f.fourcc == fourcc) return &f;
        return nullptr;
    }
    // As uvcvideo: an unknown format becomes the first, the size the nearest offered.
    void adjust(v4l2_pix_format& pix) const {
        const recorded::Format* f = find(pix.pixelformat);
        if (!f) f = &dev.formats[0];
        pix.pixelformat = f->fourcc;
        const recorded::FrameSize* best = &f->sizes[0];
        for (const auto& s : f->sizes) {
            const auto d = [&](const recorded::FrameSize& z) {
                return std::abs(int(z.width) - int(pix.width)) +
                       std::abs(int(z.height) - int(pix.height));
            };
            if (d(s) < d(*best)) best = &s;
        }
        pix.width = best->width;
        pix.height = best->height;
        pix.field = V4L2_FIELD_NONE;
        switch (pix.pixelformat) {
            case V4L2_PIX_FMT_YUYV:
                pix.bytesperline = 2 * pix.width + dev.linePadding;
                pix.sizeimage = pix.bytesperline * pix.height;
                break;
            case V4L2_PIX_FMT_NV12:
            case V4L2_PIX_FMT_YUV420:
                pix.bytesperline = pix.width + dev.linePadding;
                pix.sizeimage = pix.bytesperline * pix.height * 3 / 2;
                break;
            case V4L2_PIX_FMT_MJPEG:
                pix.bytesperline = 0;
                pix.sizeimage = pix.width * pix.height * 2;
                break;
            default:
                pix.bytesperline = pix.width * 3;
                pix.sizeimage = pix.bytesperline * pix.height;
        }
    }
    const recorded::FrameSize* size(uint32_t fourcc, uint32_t w, uint32_t h) const {
        const recorded::Format* f = find(fourcc);
        if (!f) return nullptr;
        for (const auto& s : f->sizes)
            if (s.width == w && s.height == h) return &s;
        return nullptr;
    }

    int ioctl(int fd, unsigned long request, void* arg) override {
        std::lock_guard lock(mutex);
        calls.push_back(request);
        if (fd != kFd) return -EBADF;
        if (disconnected && request != VIDIOC_STREAMOFF) return -ENODEV;
        switch (request) {
            case VIDIOC_QUERYCAP: {
                if (queryCapError) return -queryCapError;
                auto* cap = static_cast<v4l2_capability*>(arg);
                *cap = {};
                std::strncpy(reinterpret_cast<char*>(cap->driver), dev.driver.c_str(), 15);
                std::strncpy(reinterpret_cast<char*>(cap->card), dev.card.c_str(), 31);
                cap->device_caps = dev.deviceCaps;
                cap->capabilities = dev.deviceCaps | V4L2_CAP_DEVICE_CAPS;
                return 0;
            }
            case VIDIOC_ENUM_FMT: {
                auto* d = static_cast<v4l2_fmtdesc*>(arg);
                if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || d->index >= dev.formats.size())
                    return -EINVAL;
                d->pixelformat = dev.formats[d->index].fourcc;
                return 0;
            }
            case VIDIOC_ENUM_FRAMEINTERVALS: {
                auto* iv = static_cast<v4l2_frmivalenum*>(arg);
                const recorded::FrameSize* s = size(iv->pixel_format, iv->width, iv->height);
                if (!s || iv->index >= s->intervals.size()) return -EINVAL;
                iv->type = V4L2_FRMIVAL_TYPE_DISCRETE;
                iv->discrete = {s->intervals[iv->index].numerator,
                                s->intervals[iv->index].denominator};
                return 0;
            }
            case VIDIOC_TRY_FMT:
            case VIDIOC_S_FMT: {
                auto* f = static_cast<v4l2_format*>(arg);
                if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
                if (request == VIDIOC_S_FMT && !buffers.empty()) return -EBUSY;
                adjust(f->fmt.pix);
                if (request == VIDIOC_S_FMT) current = f->fmt.pix;
                return 0;
            }
            case VIDIOC_G_PARM:
            case VIDIOC_S_PARM: {
                auto* p = static_cast<v4l2_streamparm*>(arg);
                if (request == VIDIOC_S_PARM) {
                    // The nearest interval offered at the current size.
                    const recorded::FrameSize* s =
                        size(current.pixelformat, current.width, current.height);
                    const double want = double(p->parm.capture.timeperframe.numerator) /
                                        p->parm.capture.timeperframe.denominator;
                    if (s && !s->intervals.empty()) {
                        auto best = s->intervals[0];
                        for (auto i : s->intervals)
                            if (std::abs(double(i.numerator) / i.denominator - want) <
                                std::abs(double(best.numerator) / best.denominator - want))
                                best = i;
                        timePerFrame = {best.numerator, best.denominator};
                    }
                }
                *p = {};
                p->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
                p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
                p->parm.capture.timeperframe = timePerFrame;
                return 0;
            }
            case VIDIOC_REQBUFS: {
                auto* r = static_cast<v4l2_requestbuffers*>(arg);
                if (r->memory != V4L2_MEMORY_MMAP) return -EINVAL;
                if (streaming) return -EBUSY;
                r->count = std::min(r->count, grantBuffers);
                buffers.assign(r->count, std::vector<uint8_t>(current.sizeimage, 0));
                incoming.clear();
                return 0;
            }
            case VIDIOC_QUERYBUF: {
                auto* b = static_cast<v4l2_buffer*>(arg);
                if (b->index >= buffers.size()) return -EINVAL;
                b->length = static_cast<uint32_t>(buffers[b->index].size());
                b->m.offset = b->index * kOffsetStep;
                return 0;
            }
            case VIDIOC_QBUF: {
                auto* b = static_cast<v4l2_buffer*>(arg);
                if (b->index >= buffers.size()) return -EINVAL;
                if (std::find(incoming.begin(), incoming.end(), b->index) != incoming.end())
                    return -EINVAL;  // queued twice
                incoming.push_back(b->index);
                return 0;
            }
            case VIDIOC_DQBUF: {
                auto* b = static_cast<v4l2_buffer*>(arg);
                if (!streaming) return -EINVAL;
                if (incoming.empty() || framesLeft <= 0) return -EAGAIN;
                --framesLeft;
                b->index = incoming.front();
                incoming.pop_front();
                auto& mem = buffers[b->index];
                b->sequence = sequence++;
                b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | extraFlags;
                b->timestamp = {100, static_cast<long>(b->sequence) * 1000};
                if (current.pixelformat == V4L2_PIX_FMT_MJPEG) {
                    std::copy(jpeg.begin(), jpeg.end(), mem.begin());
                    b->bytesused = static_cast<uint32_t>(jpeg.size());
                } else {
                    std::fill(mem.begin(), mem.end(), static_cast<uint8_t>(b->sequence));
                    b->bytesused = static_cast<uint32_t>(mem.size());
                }
                return 0;
            }
            case VIDIOC_STREAMON:
                streaming = true;
                return 0;
            case VIDIOC_STREAMOFF:
                streaming = false;
                incoming.clear();
                return 0;
        }
        return -ENOTTY;
    }

    // The device forgets its buffers when its fd is closed, as vb2 does.
    void forgetBuffers() { buffers.clear(); }

    size_t count(unsigned long request) const {
        return static_cast<size_t>(std::count(calls.begin(), calls.end(), request));
    }
};

CameraConfig config(int w, int h, int fps = 30, int buffers = 4) {
    CameraConfig c;
    c.width = w;
    c.height = h;
    c.fps = fps;
    c.bufferCount = buffers;
    return c;
}

V4l2Camera camera(FakeV4l2& io, const CameraConfig& c,
                  V4l2FormatChoice choice = V4l2FormatChoice::Auto) {
    return V4l2Camera("v4l2:/dev/video0", "/dev/video0", c, choice, io);
}

// --- format negotiation -------------------------------------------------------------

TEST(V4l2Negotiation, PrefersNv12AndLaysOutPaddedPlanesInPlace) {
    FakeV4l2 io(recorded::vividWebcam());
    auto cam = camera(io, config(640, 480));
    ASSERT_TRUE(cam.start().ok()) << cam.start().error();
    EXPECT_EQ(cam.deviceFormat(), V4L2_PIX_FMT_NV12);
    EXPECT_EQ(cam.info().format, PixelFormat::NV12);

    FrameRef f;
    ASSERT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
    ASSERT_EQ(f->planeCount, 2);
    EXPECT_EQ(f->planes[0].stride, 640 + 64);  // the driver's bytesperline, not the width
    // Zero copy: the planes are the device buffer itself.
    const uint8_t* base = io.buffers[0].data();
    EXPECT_EQ(f->planes[0].data, base);
    EXPECT_EQ(f->planes[1].data, base + (640 + 64) * 480);
    EXPECT_EQ(f->luma().width(), 640);
}

TEST(V4l2Negotiation, WebcamTakesYuyvWhereItReachesTheRate) {
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(640, 480, 30));
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(cam.deviceFormat(), V4L2_PIX_FMT_YUYV);
    EXPECT_EQ(cam.info().format, PixelFormat::YUYV);
    EXPECT_DOUBLE_EQ(cam.info().fps, 30.0);
}

TEST(V4l2Negotiation, WebcamTakesMjpegWhenYuyvIsTooSlowAtTheSize) {
    // C920: YUYV 1280x720 runs at 10 fps at most, MJPEG at 30.
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(1280, 720, 30));
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(cam.deviceFormat(), V4L2_PIX_FMT_MJPEG);
    EXPECT_EQ(cam.info().format, PixelFormat::I420);  // decoded
    EXPECT_EQ(cam.info().width, 1280);
    EXPECT_DOUBLE_EQ(cam.info().fps, 30.0);
}

TEST(V4l2Negotiation, TakesMjpegWhenOnlyMjpegOffersTheSize) {
    FakeV4l2 io(recorded::uvcMjpegOnlyLarge());
    auto cam = camera(io, config(1280, 720, 30));
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(cam.deviceFormat(), V4L2_PIX_FMT_MJPEG);
}

TEST(V4l2Negotiation, KeepsTheNearestRawSizeWhenNoFormatHasTheWantedOne) {
    FakeV4l2 io(recorded::uvcMjpegOnlyLarge());
    io.dev.formats.pop_back();  // no MJPEG
    auto cam = camera(io, config(800, 600, 30));
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(cam.deviceFormat(), V4L2_PIX_FMT_YUYV);
    EXPECT_EQ(cam.info().width, 640);
    EXPECT_EQ(cam.info().height, 480);
}

TEST(V4l2Negotiation, FormatParameterForcesTheChoice) {
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(640, 480, 30), V4l2FormatChoice::Mjpeg);
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(cam.deviceFormat(), V4L2_PIX_FMT_MJPEG);
}

TEST(V4l2Negotiation, AsksForTheConfiguredFrameInterval) {
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(640, 480, 15));
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(io.count(VIDIOC_S_PARM), 1u);
    EXPECT_EQ(io.timePerFrame.numerator, 1u);
    EXPECT_EQ(io.timePerFrame.denominator, 15u);
    EXPECT_DOUBLE_EQ(cam.info().fps, 15.0);
}

TEST(V4l2Negotiation, BayerOnlyDeviceIsRefusedNamingWhatItOffers) {
    FakeV4l2 io(recorded::rpiUnicamBayer());
    auto cam = camera(io, config(640, 480));
    const Status st = cam.start();
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.error(),
              "camera v4l2:/dev/video0: /dev/video0 offers no NV12, YU12, YUYV or MJPG capture "
              "format (it offers: pBAA GREY)");
    EXPECT_EQ(io.closes, io.opens);  // the fd did not leak
}

TEST(V4l2Negotiation, ForcedFormatTheDeviceLacksIsRefused) {
    FakeV4l2 io(recorded::vividWebcam());
    auto cam = camera(io, config(640, 480), V4l2FormatChoice::Mjpeg);
    const Status st = cam.start();
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.error(),
              "camera v4l2:/dev/video0: /dev/video0 offers no MJPG capture format (it offers: "
              "YUYV RGB3 NV12 YU12)");
}

// --- device errors ------------------------------------------------------------------

TEST(V4l2Errors, MissingDevice) {
    FakeV4l2 io(recorded::uvcC920());
    io.openError = ENOENT;
    auto cam = camera(io, config(640, 480));
    EXPECT_EQ(cam.start().error(),
              "camera v4l2:/dev/video0: cannot open /dev/video0: No such file or directory (is the "
              "camera plugged in? access needs group 'video')");
}

TEST(V4l2Errors, ForbiddenDeviceNamesTheGroup) {
    FakeV4l2 io(recorded::uvcC920());
    io.openError = EACCES;
    auto cam = camera(io, config(640, 480));
    EXPECT_EQ(cam.start().error(),
              "camera v4l2:/dev/video0: cannot open /dev/video0: Permission denied (add the "
              "user to group 'video')");
}

TEST(V4l2Errors, CodecNodeIsNotACaptureDevice) {
    FakeV4l2 io(recorded::rpiCodec());
    auto cam = camera(io, config(640, 480));
    EXPECT_EQ(cam.start().error(),
              "camera v4l2:/dev/video0: /dev/video0 ('bcm2835-codec-decode') is not a video "
              "capture device");
    EXPECT_EQ(io.closes, 1);
}

TEST(V4l2Errors, NonV4l2Node) {
    FakeV4l2 io(recorded::uvcC920());
    io.queryCapError = ENOTTY;
    auto cam = camera(io, config(640, 480));
    EXPECT_EQ(cam.start().error(), "camera v4l2:/dev/video0: /dev/video0 is not a V4L2 device");
}

TEST(V4l2Errors, TooFewBuffersGranted) {
    FakeV4l2 io(recorded::uvcC920());
    io.grantBuffers = 1;
    auto cam = camera(io, config(640, 480));
    EXPECT_EQ(cam.start().error(),
              "camera v4l2:/dev/video0: /dev/video0 granted 1 buffer(s); streaming needs at "
              "least 2");
    EXPECT_EQ(io.mapped, 0);
    EXPECT_EQ(io.closes, io.opens);
}

// --- streaming ----------------------------------------------------------------------

TEST(V4l2Streaming, HeldFramesStarveTheRingAndReleaseRequeuesThem) {
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(640, 480, 30, 4));
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(cam.buffersInRing(), 4);
    EXPECT_EQ(io.incoming.size(), 4u);  // all queued before STREAMON

    std::vector<FrameRef> held(4);
    for (int i = 0; i < 4; ++i) {
        ASSERT_EQ(cam.capture(held[i], 100), CaptureStatus::Ok);
        EXPECT_EQ(held[i]->sequence, static_cast<uint64_t>(i));
        EXPECT_EQ(held[i]->timestampUs, 100 * 1000000 + i * 1000);
        EXPECT_EQ(held[i]->planes[0].data[0], static_cast<uint8_t>(i));  // the device's pixels
    }
    EXPECT_TRUE(io.incoming.empty());

    FrameRef next;
    // Every buffer is held: the consumer is slow, the camera has not stalled.
    EXPECT_EQ(cam.capture(next, 0), CaptureStatus::Starved);

    FrameRef copy = held[2];  // two holders of one frame
    held[2].reset();
    EXPECT_TRUE(io.incoming.empty());  // still held by `copy`
    copy.reset();
    ASSERT_EQ(io.incoming.size(), 1u);  // back to the driver on the last release
    EXPECT_EQ(io.incoming.front(), 2u);

    ASSERT_EQ(cam.capture(next, 100), CaptureStatus::Ok);
    EXPECT_EQ(next->sequence, 4u);
    EXPECT_EQ(next->planes[0].data, io.buffers[2].data());
}

TEST(V4l2Streaming, FramesReleasedOnAnotherThreadComeBackToTheRing) {
    // The tracker releases frames on its own thread: recycle() must requeue safely while
    // the capture thread dequeues. Every frame comes back, in order, none twice.
    FakeV4l2 io(recorded::uvcC920());
    io.framesLeft = 400;
    auto cam = camera(io, config(640, 480, 30, 4));
    ASSERT_TRUE(cam.start().ok());
    std::mutex m;
    std::deque<FrameRef> handoff;
    bool done = false;
    std::thread consumer([&] {
        for (;;) {
            FrameRef f;
            {
                std::lock_guard lock(m);
                if (!handoff.empty()) {
                    f = std::move(handoff.front());
                    handoff.pop_front();
                } else if (done) {
                    return;
                }
            }
            f.reset();  // recycle() on this thread
            std::this_thread::yield();
        }
    });
    uint64_t expected = 0;
    int got = 0;
    while (got < 400) {
        FrameRef f;
        const CaptureStatus st = cam.capture(f, 0);
        if (st == CaptureStatus::Timeout || st == CaptureStatus::Starved) {
            std::this_thread::yield();
            continue;
        }
        ASSERT_EQ(st, CaptureStatus::Ok);
        EXPECT_EQ(f->sequence, expected++);
        ++got;
        std::lock_guard lock(m);
        handoff.push_back(std::move(f));
    }
    {
        std::lock_guard lock(m);
        done = true;
    }
    consumer.join();
    EXPECT_EQ(io.incoming.size(), 4u);  // all four buffers back with the driver
}

TEST(V4l2Streaming, ErrorFlaggedBufferIsMarkedCorrupt) {
    FakeV4l2 io(recorded::uvcC920());
    io.extraFlags = V4L2_BUF_FLAG_ERROR;
    auto cam = camera(io, config(640, 480));
    ASSERT_TRUE(cam.start().ok());
    FrameRef f;
    ASSERT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
    EXPECT_TRUE(f->corrupt);
}

TEST(V4l2Streaming, StalledDeviceTimesOut) {
    FakeV4l2 io(recorded::uvcC920());
    io.framesLeft = 0;
    auto cam = camera(io, config(640, 480));
    ASSERT_TRUE(cam.start().ok());
    FrameRef f;
    EXPECT_EQ(cam.capture(f, 50), CaptureStatus::Timeout);
    EXPECT_FALSE(f);
}

TEST(V4l2Streaming, FrameHeldAcrossStopStaysMappedUntilReleased) {
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(640, 480));
    ASSERT_TRUE(cam.start().ok());
    FrameRef f;
    ASSERT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
    cam.stop();
    EXPECT_EQ(io.count(VIDIOC_STREAMOFF), 1u);
    EXPECT_EQ(io.closes, 1);
    EXPECT_EQ(io.mapped, 4);  // the held frame keeps its session's buffers mapped
    EXPECT_EQ(f->planes[0].data[0], 0);
    const size_t qbufs = io.count(VIDIOC_QBUF);
    f.reset();
    EXPECT_EQ(io.mapped, 0);
    EXPECT_EQ(io.count(VIDIOC_QBUF), qbufs);  // never queued to a closed device
    FrameRef g;
    EXPECT_EQ(cam.capture(g, 0), CaptureStatus::Error);
    EXPECT_EQ(cam.error(), "camera v4l2:/dev/video0: not started");
}

TEST(V4l2Streaming, RestartWhileAFrameIsHeldUsesAFreshSession) {
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(640, 480));
    ASSERT_TRUE(cam.start().ok());
    FrameRef old;
    ASSERT_EQ(cam.capture(old, 100), CaptureStatus::Ok);
    cam.stop();
    io.forgetBuffers();  // closing the fd freed the driver's queue
    ASSERT_TRUE(cam.start().ok()) << cam.start().error();
    EXPECT_EQ(io.mapped, 8);
    FrameRef fresh;
    ASSERT_EQ(cam.capture(fresh, 100), CaptureStatus::Ok);
    old.reset();
    EXPECT_EQ(io.mapped, 4);  // the old session is gone, the new one untouched
    EXPECT_EQ(io.incoming.size(), 3u);
}

TEST(V4l2Streaming, UnpluggedDeviceIsReportedAsDisconnectAndRecovers) {
    FakeV4l2 io(recorded::uvcC920());
    auto cam = camera(io, config(640, 480));
    ASSERT_TRUE(cam.start().ok());
    FrameRef f;
    ASSERT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
    io.disconnected = true;
    EXPECT_EQ(cam.capture(f, 100), CaptureStatus::Disconnected);
    EXPECT_EQ(cam.error(), "camera v4l2:/dev/video0: /dev/video0 was disconnected");
    f.reset();  // no QBUF to a dead device, no crash
    cam.stop();
    EXPECT_EQ(io.mapped, 0);

    io.disconnected = false;  // plugged back in
    io.forgetBuffers();
    io.streaming = false;
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
}

// --- MJPEG --------------------------------------------------------------------------

// A JPEG as webcams send it: left half white, right half black, in the given subsampling.
std::vector<uint8_t> makeJpeg(int w, int h, int subsamp) {
    std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                rgb[(static_cast<size_t>(y) * w + x) * 3 + c] = x < w / 2 ? 255 : 0;
    tjhandle tj = tjInitCompress();
    unsigned char* out = nullptr;
    unsigned long size = 0;
    EXPECT_EQ(tjCompress2(tj, rgb.data(), w, 0, h, TJPF_RGB, &out, &size, subsamp, 90, 0), 0);
    std::vector<uint8_t> jpeg(out, out + size);
    tjFree(out);
    tjDestroy(tj);
    return jpeg;
}

class V4l2Mjpeg : public ::testing::TestWithParam<int> {};

TEST_P(V4l2Mjpeg, DecodesIntoAnI420PoolSlotAndRequeuesAtOnce) {
    FakeV4l2 io(recorded::uvcMjpegOnlyLarge());
    io.jpeg = makeJpeg(1280, 720, GetParam());
    auto cam = camera(io, config(1280, 720, 30, 3));
    ASSERT_TRUE(cam.start().ok());
    FrameRef f;
    ASSERT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
    EXPECT_EQ(io.incoming.size(), 3u);  // the device buffer went straight back
    ASSERT_EQ(f->format, PixelFormat::I420);
    ASSERT_EQ(f->width, 1280);
    EXPECT_FALSE(f->corrupt);
    EXPECT_EQ(f->sequence, 0u);
    const GrayView y = f->luma();
    EXPECT_GT(y(100, 360), 245);  // white half (JFIF full range)
    EXPECT_LT(y(1180, 360), 10);  // black half
    EXPECT_NEAR(f->planes[1].data[f->planes[1].stride * 100 + 50], 128, 3);  // grey: no chroma
    EXPECT_NEAR(f->planes[2].data[f->planes[2].stride * 100 + 590], 128, 3);
    // Not the device's memory: a pool slot.
    for (const auto& b : io.buffers) EXPECT_NE(f->planes[0].data, b.data());
}
INSTANTIATE_TEST_SUITE_P(Subsampling, V4l2Mjpeg,
                         ::testing::Values(TJSAMP_420, TJSAMP_422, TJSAMP_444, TJSAMP_GRAY));

TEST(V4l2MjpegErrors, GarbledJpegIsDeliveredMarkedCorrupt) {
    FakeV4l2 io(recorded::uvcMjpegOnlyLarge());
    io.jpeg = makeJpeg(1280, 720, TJSAMP_422);
    io.jpeg.resize(io.jpeg.size() / 3);  // a USB transfer cut short
    auto cam = camera(io, config(1280, 720));
    ASSERT_TRUE(cam.start().ok());
    FrameRef f;
    ASSERT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
    EXPECT_TRUE(f->corrupt);

    io.jpeg.assign(1000, 0x55);  // not a JPEG at all
    ASSERT_EQ(cam.capture(f, 100), CaptureStatus::Ok);
    EXPECT_TRUE(f->corrupt);
}

TEST(V4l2MjpegErrors, AllSlotsHeldDropsFramesButKeepsTheDeviceFed) {
    FakeV4l2 io(recorded::uvcMjpegOnlyLarge());
    io.jpeg = makeJpeg(640, 480, TJSAMP_422);
    auto cam = camera(io, config(640, 480, 30, 2), V4l2FormatChoice::Mjpeg);
    ASSERT_TRUE(cam.start().ok());
    ASSERT_EQ(cam.deviceFormat(), V4L2_PIX_FMT_MJPEG);
    FrameRef a, b, c;
    ASSERT_EQ(cam.capture(a, 100), CaptureStatus::Ok);
    ASSERT_EQ(cam.capture(b, 100), CaptureStatus::Ok);
    EXPECT_EQ(cam.capture(c, 0), CaptureStatus::Starved);  // no free slot: frame dropped
    EXPECT_EQ(io.incoming.size(), 2u);                     // ...but its buffer was requeued
    a.reset();
    ASSERT_EQ(cam.capture(c, 100), CaptureStatus::Ok);
    EXPECT_EQ(c->sequence, 3u);  // the gap shows the dropped frame
}

// --- the real backend on this machine -----------------------------------------------

TEST(V4l2Device, AbsentVideo0FailsWithOneLine) {
    struct stat st {};
    if (stat("/dev/video0", &st) == 0) GTEST_SKIP() << "/dev/video0 exists on this machine";
    auto cam = openCamera("v4l2:/dev/video0", CameraConfig{});
    ASSERT_TRUE(cam.ok()) << cam.error();
    const Status started = (*cam)->start();
    EXPECT_EQ(started.error(),
              "camera v4l2:/dev/video0: cannot open /dev/video0: No such file or directory (is the "
              "camera plugged in? access needs group 'video')");
}

TEST(V4l2Device, NodeThatIsNotV4l2FailsWithOneLine) {
    auto cam = openCamera("v4l2:/dev/null", CameraConfig{});
    ASSERT_TRUE(cam.ok()) << cam.error();
    EXPECT_EQ((*cam)->start().error(), "camera v4l2:/dev/null: /dev/null is not a V4L2 device");
}

TEST(V4l2Device, ProcessExitsWithOneLineWhenVideo0IsAbsent) {
    struct stat st {};
    if (stat("/dev/video0", &st) == 0) GTEST_SKIP() << "/dev/video0 exists on this machine";
    if (!proc::mirrorBuilt()) GTEST_SKIP() << "avatar-mirror is not built";
    const auto run =
        proc::runMirror("--camera v4l2:/dev/video0 --display none --button none --frames 1");
    EXPECT_NE(run.exitCode, 0);
    EXPECT_EQ(proc::ownLines(run.output),
              "avatar-mirror: error: camera v4l2:/dev/video0: cannot open /dev/video0: No such "
              "file or directory (is the camera plugged in? access needs group 'video')\n");
}

TEST(V4l2Device, UriIsChecked) {
    EXPECT_EQ(openCamera("v4l2:/dev/video0?format=rgb", CameraConfig{}).error(),
              "camera v4l2:/dev/video0?format=rgb: format='rgb' is not one of auto, nv12, i420, "
              "yuyv, mjpeg");
    EXPECT_EQ(openCamera("v4l2:/dev/video0?fmt=nv12", CameraConfig{}).error(),
              "camera: URI 'v4l2:/dev/video0?fmt=nv12': unknown parameter 'fmt' (known: format)");
    EXPECT_EQ(openCamera("v4l2", CameraConfig{}).error(),
              "camera v4l2: needs a device path, e.g. v4l2:/dev/video0");
}

}  // namespace
}  // namespace am::hal
