// V4L2 capture camera: single-planar video capture nodes (USB webcams through uvcvideo,
// simple CSI bridges, vivid), mmap streaming with a ring of device buffers.
//
// Raw formats (NV12, YU12, YUYV) are handed out zero-copy: each device buffer is a Frame
// slot owned by this camera, and recycle() (the last FrameRef dropped, any thread) queues
// it back to the driver. MJPEG is decoded into an I420 FramePool slot and the device
// buffer goes back at once. Frames still held after stop() stay mapped until released.
//
// Every system call goes through a V4l2Io (v4l2_io.h), the kernel in production.
// Threads: start(), stop() and capture() belong to one thread (the capture thread);
// recycle() may run on any.
#pragma once

#include <linux/videodev2.h>

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hal/camera.h"
#include "hal/frame_pool.h"
#include "v4l2_io.h"

namespace am::hal {

class MjpegDecoder;

enum class V4l2FormatChoice { Auto, Nv12, I420, Yuyv, Mjpeg };

class V4l2Camera final : public Camera, public FrameOwner {
public:
    // `uriText` names the camera in messages; `io` is borrowed for the camera's lifetime.
    V4l2Camera(std::string uriText, std::string path, const CameraConfig& config,
               V4l2FormatChoice choice, V4l2Io& io);
    ~V4l2Camera() override;

    Status start() override;
    void stop() override;
    CaptureStatus capture(FrameRef& frame, int timeoutMs) override;
    CameraInfo info() const override;
    std::string error() const override;

    void recycle(Frame& frame) override;

    // The fourcc streaming from the device (0 before start()), e.g. V4L2_PIX_FMT_MJPEG.
    uint32_t deviceFormat() const { return fourcc_; }
    int buffersInRing() const;

private:
    struct Buffer {
        Frame frame;
        void* memory = nullptr;
        size_t length = 0;
        uint32_t index = 0;
        bool queued = false;
    };
    // The buffers of one streaming session. It outlives stop() while frames are held.
    struct Ring {
        V4l2Fd fd;
        std::vector<std::unique_ptr<Buffer>> buffers;
        int outstanding = 0;
        bool live = false;
    };
    struct Negotiated {
        uint32_t fourcc = 0;
        int width = 0;
        int height = 0;
        uint32_t bytesPerLine = 0;
        uint32_t sizeImage = 0;
    };

    Error fail(const std::string& what) const;  // "camera URI: what"
    Result<Negotiated> negotiate(int fd);
    double maxFps(int fd, uint32_t fourcc, int width, int height);
    void setFrameRate(int fd);
    Status allocate(Ring& ring, const Negotiated& format);
    Status layout(Buffer& buffer, const Negotiated& format);
    int queue(Ring& ring, Buffer& buffer);     // caller holds mutex_
    void release(std::unique_ptr<Ring> ring);  // caller holds mutex_
    void collectRetired();                     // caller holds mutex_
    CaptureStatus decodeInto(Buffer& buffer, const v4l2_buffer& dq, FrameRef& out);

    const std::string uriText_;
    const std::string path_;
    const CameraConfig config_;
    const V4l2FormatChoice choice_;
    V4l2Io& io_;

    mutable std::mutex mutex_;  // guards rings and buffer states (recycle runs on any thread)
    std::condition_variable returned_;
    std::unique_ptr<Ring> ring_;
    std::vector<std::unique_ptr<Ring>> retired_;

    uint32_t fourcc_ = 0;
    CameraInfo info_;
    std::string error_;
    FramePool pool_;                         // decoded MJPEG frames
    std::unique_ptr<MjpegDecoder> decoder_;  // made when MJPEG is negotiated (if built)
};

// The fourcc as four characters, "MJPG".
std::string fourccText(uint32_t fourcc);

}  // namespace am::hal
