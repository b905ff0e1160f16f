#include "hal/frame_pool.h"

#include <cassert>

namespace am::hal {

FramePool::~FramePool() {
    // Frames still referenced would call back into a dead pool: wait for them briefly.
    // Owners must release every frame before the camera goes; this is a last defence.
    waitAllFree(1000);
}

void FramePool::configure(PixelFormat format, int width, int height, int count) {
    std::lock_guard lock(mutex_);
    assert(free_.size() == slots_.size() && "configure() with frames outstanding");
    const size_t bytes = frameBytes(format, width, height);
    const size_t slotBytes = (bytes + 63) & ~size_t{63};
    memory_.assign(slotBytes * static_cast<size_t>(count), 0);
    slots_.clear();
    free_.clear();
    for (int i = 0; i < count; ++i) {
        auto frame = std::make_unique<Frame>();
        frame->setOwner(this);
        layoutPlanes(*frame, format, width, height, memory_.data() + slotBytes * i);
        free_.push_back(frame.get());
        slots_.push_back(std::move(frame));
    }
}

FrameRef FramePool::acquire(int timeoutMs) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::milliseconds(timeoutMs), [&] { return !free_.empty(); }))
        return {};
    Frame* frame = free_.back();
    free_.pop_back();
    frame->corrupt = false;
    return FrameRef(frame);
}

bool FramePool::waitAllFree(int timeoutMs) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, std::chrono::milliseconds(timeoutMs),
                        [&] { return free_.size() == slots_.size(); });
}

int FramePool::outstanding() const {
    std::lock_guard lock(mutex_);
    return static_cast<int>(slots_.size() - free_.size());
}

void FramePool::recycle(Frame& frame) {
    {
        std::lock_guard lock(mutex_);
        free_.push_back(&frame);
    }
    cv_.notify_all();
}

}  // namespace am::hal
