// SimTimeline: what the simulated cameras (file:, synthetic:) share around making a frame:
// when the next one is due (pace=realtime|consumer) and the faults a real camera has (stall,
// disconnect and reconnect, a damaged frame), with the URI parameters that ask for them.
// The camera only makes the pixels. Fault frame numbers count delivered frames from 0;
// each fault happens once (a damage lasts corrupt_count frames), or with faults_every=N
// once in every N delivered frames, at the same offsets (for soak runs).
#pragma once

#include <cstdint>
#include <string>

#include "core/frame.h"
#include "core/result.h"
#include "hal/camera.h"
#include "hal/frame_pool.h"
#include "hal/uri.h"

namespace am::hal {

struct SimFaults {
    long stallAt = -1, stallMs = 0;
    bool stallDrops = false;  // stall_drops=1: the stall's frames are lost, the scene goes on
    long disconnectAt = -1, reconnectMs = 0;
    long corruptAt = -1, corruptCount = 1;
    long every = 0;  // faults_every: 0 once, else the faults' period in delivered frames
};

// pace=realtime|consumer: true for consumer; absent, `consumerByDefault`.
Result<bool> parseSimPace(const Uri& uri, bool consumerByDefault);
// stall_at, stall_ms, stall_drops, disconnect_at, reconnect_ms, corrupt_at, corrupt_count,
// faults_every.
Result<SimFaults> parseSimFaults(const Uri& uri);

class SimTimeline {
public:
    // `uri` names the camera in error messages.
    SimTimeline(std::string uri, bool consumerPace, SimFaults faults);

    bool consumerPace() const { return consumerPace_; }
    // Pool slots for the camera's FramePool given the configured buffer count.
    int poolSlots(int bufferCount) const;
    // Frames delivered so far: the next frame's sequence number.
    long delivered() const { return delivered_; }

    // Camera::start(), before opening anything: refused while the simulated device is away.
    Status reconnect();
    // Camera::start(), once open: streaming from now.
    void start();
    void stop() { streaming_ = false; }

    // Camera::capture() up to the pixels: plays the faults due, then (unless `exhausted`,
    // which gives EndOfStream) waits for the frame's time and takes a slot from `pool`.
    // Ok: `frame` is the slot to fill. Disconnected and Error set `error`.
    CaptureStatus next(FramePool& pool, int timeoutMs, bool exhausted, FrameRef& frame,
                       std::string& error);
    // After next() gave a frame, before its pixels: the clip's frames that a stall with
    // stall_drops=1 has just swallowed (a live camera's scene goes on while it stalls):
    // round(stall_ms * fps / 1000) once per stall, else 0. The camera skips them; under
    // consumer pace the clip's clock moves on by as much (deliver()).
    long takeDropped(double fps);
    // After the pixels: damages the frame if asked, stamps it and schedules the next one.
    // Realtime pace stamps the delivery time. Consumer pace stamps the clip's own time (the
    // first frame's delivery time plus sequence / fps), so that what the tracker does with
    // time (the feature filters, the landmark checks) does not depend on how fast this
    // machine happens to process; the latency statistic then measures nothing real.
    void deliver(Frame& frame, double fps);

private:
    std::string uri_;
    bool consumerPace_;
    SimFaults faults_;

    bool streaming_ = false;
    long delivered_ = 0;
    int64_t nextDueUs_ = 0;
    int64_t firstUs_ = -1;  // consumer pace: the first frame's delivery time
    long dropped_ = 0;      // frames the stalls swallowed (stall_drops), all told
    bool dropPending_ = false;
    // The fault period (faults_every) of delivered_, and the offset in it.
    long period() const { return faults_.every > 0 ? delivered_ / faults_.every : 0; }
    long offset() const { return faults_.every > 0 ? delivered_ % faults_.every : delivered_; }

    long stalledPeriod_ = -1;  // the period whose stall has happened
    int64_t stallUntilUs_ = 0;
    long disconnectedPeriod_ = -1;
    int64_t disconnectedAtUs_ = 0;
};

}  // namespace am::hal
