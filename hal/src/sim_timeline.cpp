#include "sim_timeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <utility>

#include "core/clock.h"

namespace am::hal {
namespace {

void sleepUntil(int64_t us) {
    const int64_t now = monotonicUs();
    if (us > now) std::this_thread::sleep_for(std::chrono::microseconds(us - now));
}

// What a damaged transfer looks like: the lower part of the image is stripes of
// garbage, and the device says so.
void damage(Frame& frame) {
    frame.corrupt = true;
    const Plane& y = frame.planes[0];
    for (int row = frame.height / 2; row < frame.height; ++row)
        for (int x = 0; x < frame.width; ++x)
            y.data[row * y.stride + x] = static_cast<uint8_t>((x * 37 + row * 101) & 0xff);
}

}  // namespace

Result<bool> parseSimPace(const Uri& uri, bool consumerByDefault) {
    const auto it = uri.params.find("pace");
    if (it == uri.params.end()) return consumerByDefault;
    if (it->second == "consumer") return true;
    if (it->second == "realtime") return false;
    return fail("camera '" + uri.text + "': pace='" + it->second + "' is not realtime or consumer");
}

Result<SimFaults> parseSimFaults(const Uri& uri) {
    auto stallAt = uri.intParam("stall_at", -1, 0, 1L << 40);
    auto stallMs = uri.intParam("stall_ms", 2000, 0, 600000);
    auto stallDrops = uri.boolParam("stall_drops", false);
    if (!stallDrops) return fail("camera " + stallDrops.error());
    auto disconnectAt = uri.intParam("disconnect_at", -1, 0, 1L << 40);
    auto reconnectMs = uri.intParam("reconnect_ms", 1000, 0, 600000);
    auto corruptAt = uri.intParam("corrupt_at", -1, 0, 1L << 40);
    auto corruptCount = uri.intParam("corrupt_count", 1, 1, 1L << 40);
    auto every = uri.intParam("faults_every", 0, 0, 1L << 40);
    for (const std::string* e :
         {&stallAt.error(), &stallMs.error(), &disconnectAt.error(), &reconnectMs.error(),
          &corruptAt.error(), &corruptCount.error(), &every.error()})
        if (!e->empty()) return fail("camera " + *e);
    if (*every > 0)
        for (const long at : {*stallAt, *disconnectAt, *corruptAt + *corruptCount - 1})
            if (at >= *every)
                return fail("camera '" + uri.text + "': faults_every=" + std::to_string(*every) +
                            " must be above every fault's frame (" + std::to_string(at) + ")");
    SimFaults f;
    f.stallAt = *stallAt;
    f.stallMs = *stallMs;
    f.stallDrops = *stallDrops;
    f.disconnectAt = *disconnectAt;
    f.reconnectMs = *reconnectMs;
    f.corruptAt = *corruptAt;
    f.corruptCount = *corruptCount;
    f.every = *every;
    return f;
}

SimTimeline::SimTimeline(std::string uri, bool consumerPace, SimFaults faults)
    : uri_(std::move(uri)), consumerPace_(consumerPace), faults_(faults) {}

int SimTimeline::poolSlots(int bufferCount) const {
    // Consumer pace hands out one frame at a time; realtime needs one in flight and one to fill.
    return std::max(consumerPace_ ? 1 : 2, bufferCount);
}

Status SimTimeline::reconnect() {
    if (disconnectedAtUs_ != 0) {
        const int64_t back = disconnectedAtUs_ + faults_.reconnectMs * 1000;
        if (monotonicUs() < back)
            return fail("camera " + uri_ + ": device not present (simulated disconnect)");
        disconnectedAtUs_ = 0;
    }
    return {};
}

void SimTimeline::start() {
    streaming_ = true;
    nextDueUs_ = monotonicUs();
}

CaptureStatus SimTimeline::next(FramePool& pool, int timeoutMs, bool exhausted, FrameRef& frame,
                                std::string& error) {
    if (disconnectedAtUs_ != 0 || !streaming_) {
        error = "camera " + uri_ + ": device disconnected";
        return disconnectedAtUs_ != 0 ? CaptureStatus::Disconnected : CaptureStatus::Error;
    }
    const int64_t now = monotonicUs();
    const int64_t deadline = now + int64_t{timeoutMs} * 1000;
    if (stallUntilUs_ != 0) {
        if (now < stallUntilUs_) {
            sleepUntil(std::min(deadline, stallUntilUs_));
            if (monotonicUs() < stallUntilUs_) return CaptureStatus::Timeout;
        }
        stallUntilUs_ = 0;
        nextDueUs_ = monotonicUs();
    }
    if (offset() == faults_.stallAt && stalledPeriod_ != period()) {
        stalledPeriod_ = period();
        stallUntilUs_ = now + faults_.stallMs * 1000;
        dropPending_ = faults_.stallDrops;
        // The stall starts with this call, which waits it out up to its own timeout.
        return next(pool, timeoutMs, exhausted, frame, error);
    }
    if (offset() == faults_.disconnectAt && disconnectedPeriod_ != period()) {
        disconnectedPeriod_ = period();
        disconnectedAtUs_ = now;
        streaming_ = false;
        error = "camera " + uri_ + ": device disconnected (simulated)";
        return CaptureStatus::Disconnected;
    }
    // After the faults, so that one due at the last frame still happens.
    if (exhausted) return CaptureStatus::EndOfStream;

    if (consumerPace_) {
        if (!pool.waitAllFree(timeoutMs)) return CaptureStatus::Starved;  // the consumer is slow
    } else if (nextDueUs_ > now) {
        if (nextDueUs_ > deadline) {
            sleepUntil(deadline);
            return CaptureStatus::Timeout;
        }
        sleepUntil(nextDueUs_);
    }
    frame = pool.acquire(std::max<int64_t>(0, (deadline - monotonicUs()) / 1000));
    if (!frame) return CaptureStatus::Starved;  // every buffer is held downstream
    return CaptureStatus::Ok;
}

long SimTimeline::takeDropped(double fps) {
    if (!dropPending_) return 0;
    dropPending_ = false;
    const long n = std::lround(static_cast<double>(faults_.stallMs) * fps * 1e-3);
    dropped_ += n;
    return n;
}

void SimTimeline::deliver(Frame& frame, double fps) {
    if (faults_.corruptAt >= 0 && offset() >= faults_.corruptAt &&
        offset() - faults_.corruptAt < faults_.corruptCount)
        damage(frame);
    frame.sequence = static_cast<uint64_t>(delivered_++);
    frame.timestampUs = monotonicUs();
    frame.deliveredUs = frame.timestampUs;
    if (consumerPace_) {
        if (firstUs_ < 0) firstUs_ = frame.timestampUs;
        frame.timestampUs =
            firstUs_ +
            std::llround(static_cast<double>(static_cast<long>(frame.sequence) + dropped_) * 1e6 /
                         fps);
    }
    // Due one period after this frame, but never more than a second of catching up.
    nextDueUs_ =
        std::max(nextDueUs_, frame.timestampUs - 1000000) + static_cast<int64_t>(1e6 / fps);
}

}  // namespace am::hal
