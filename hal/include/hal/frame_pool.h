// FramePool: a fixed set of frame slots in one allocation, for cameras whose frames live
// in ordinary memory (file and synthetic cameras, V4L2's MJPEG decode). acquire() hands
// out a free slot; the slot comes back when its last FrameRef is dropped.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <vector>

#include "core/frame.h"

namespace am::hal {

class FramePool final : public FrameOwner {
public:
    FramePool() = default;
    FramePool(const FramePool&) = delete;
    FramePool& operator=(const FramePool&) = delete;
    ~FramePool();

    // (Re)allocates `count` slots of this format and size. No frame may be outstanding.
    void configure(PixelFormat format, int width, int height, int count);

    // A free slot with its planes laid out, or an empty ref after timeoutMs (every slot held).
    FrameRef acquire(int timeoutMs);

    // Blocks until every slot is back (the consumer has released everything), up to timeoutMs.
    bool waitAllFree(int timeoutMs);

    int outstanding() const;
    int capacity() const { return static_cast<int>(slots_.size()); }

    void recycle(Frame& frame) override;

private:
    std::vector<uint8_t> memory_;
    std::vector<std::unique_ptr<Frame>> slots_;
    std::vector<Frame*> free_;
    mutable std::mutex mutex_;
    std::condition_variable cv_;
};

}  // namespace am::hal
