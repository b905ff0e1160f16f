// Camera frames: planes in the camera's own buffer, handed back when the last user is done.
//
// A Frame lives in a slot owned by its camera (a FramePool or a backend's buffer ring).
// Users hold it through FrameRef, an intrusive reference count: copying a FrameRef is
// two atomic operations and never allocates, and dropping the last one calls the owner's
// recycle(), which re-queues the buffer to the device. So a frame that the tracker and
// the renderer both use goes back to the camera only after both are done with it.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>

#include "core/image.h"

namespace am {

enum class PixelFormat : uint8_t {
    I420,   // planar Y, U, V; chroma halved in both directions
    NV12,   // planar Y, interleaved UV; chroma halved in both directions
    YUYV,   // packed Y0 U Y1 V; chroma halved horizontally
    RGB24,  // packed R G B in memory order (libcamera BGR888, V4L2 RGB24): sensors without
            // an ISP, such as vimc; converted to 4:2:0 once, by the tracker's adapter
};

std::string_view toString(PixelFormat format);

struct Plane {
    uint8_t* data = nullptr;
    std::ptrdiff_t stride = 0;  // bytes per row
    size_t size = 0;            // bytes in the plane
};

class Frame;

// Whoever owns frame slots: receives each frame back when its last FrameRef is dropped.
// recycle() may be called from any thread.
class FrameOwner {
public:
    virtual void recycle(Frame& frame) = 0;

protected:
    ~FrameOwner() = default;
};

class Frame {
public:
    PixelFormat format = PixelFormat::I420;
    int width = 0;
    int height = 0;
    std::array<Plane, 3> planes{};
    int planeCount = 0;
    uint64_t sequence = 0;    // as the camera counts, gaps mean dropped frames
    int64_t timestampUs = 0;  // capture time, CLOCK_MONOTONIC
    // A simulated camera's delivery time, CLOCK_MONOTONIC (0 for a real camera). Under
    // pace=consumer its timestampUs is the clip's own time, which runs ahead of or behind the
    // clock: latency is counted from here then (latencyOriginUs()).
    int64_t deliveredUs = 0;
    bool corrupt = false;  // the device flagged this buffer as damaged

    Frame() = default;
    Frame(const Frame&) = delete;
    Frame& operator=(const Frame&) = delete;

    // Where capture-to-track and capture-to-present latency start: the capture time, or a
    // simulated camera's delivery.
    int64_t latencyOriginUs() const { return deliveredUs > 0 ? deliveredUs : timestampUs; }

    // Binds this slot to the owner that gets it back; done once when the slot is made.
    void setOwner(FrameOwner* owner) { owner_ = owner; }

    // The luma plane as a grey image; empty for packed formats (YUYV), which the caller
    // converts with extractLuma().
    GrayView luma() const;

private:
    friend class FrameRef;
    std::atomic<int> refs_{0};
    FrameOwner* owner_ = nullptr;
};

class FrameRef {
public:
    FrameRef() = default;
    explicit FrameRef(Frame* frame) : frame_(frame) {
        if (frame_) frame_->refs_.fetch_add(1, std::memory_order_relaxed);
    }
    FrameRef(const FrameRef& other) : FrameRef(other.frame_) {}
    FrameRef(FrameRef&& other) noexcept : frame_(std::exchange(other.frame_, nullptr)) {}
    FrameRef& operator=(FrameRef other) noexcept {
        std::swap(frame_, other.frame_);
        return *this;
    }
    ~FrameRef() { reset(); }

    void reset() {
        Frame* frame = std::exchange(frame_, nullptr);
        if (frame && frame->refs_.fetch_sub(1, std::memory_order_acq_rel) == 1 && frame->owner_)
            frame->owner_->recycle(*frame);
    }

    Frame* get() const { return frame_; }
    Frame* operator->() const { return frame_; }
    Frame& operator*() const { return *frame_; }
    explicit operator bool() const { return frame_ != nullptr; }

private:
    Frame* frame_ = nullptr;
};

// Bytes needed for a frame of this format and size with tightly packed rows.
size_t frameBytes(PixelFormat format, int width, int height);

// Points the planes of `frame` into `memory` (frameBytes() long) with tightly packed rows.
void layoutPlanes(Frame& frame, PixelFormat format, int width, int height, uint8_t* memory);

// Copies the luma of any format into `out` (resized, no allocation once large enough).
void extractLuma(const Frame& frame, GrayImage& out);

// Converts a frame to interleaved RGB (BT.601 limited range, as cameras deliver).
void frameToRgb(const Frame& frame, RgbImage& out);

// Converts interleaved RGB to an I420 frame's planes (the frame's buffer must be large
// enough for the RGB image's size).
void rgbToI420(const RgbImage& rgb, Frame& frame);

}  // namespace am
