// LatencyWindow: the last minute of one stage's timings, for percentiles.
//
// A fixed ring of time-stamped samples written by one thread (the stage's) and read by
// another (the main thread, once a second): add() is two atomic stores and never allocates,
// so it can run per frame. Each sample packs its time (ms since the window's epoch, 40 bits:
// 34 years) and its value (us, 24 bits: values above 16.7 s are kept as 16.7 s) into one
// 64-bit atomic, so a reader racing a writer sees either the old or the new sample, never a
// torn one. At more than kCapacity samples a minute (136 fps) the window holds the newest
// kCapacity, which the `samples` count shows.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace am::app {

struct Percentiles {
    long samples = 0;  // samples in the window (0: p50/p95/p99 mean nothing)
    double p50Ms = 0, p95Ms = 0, p99Ms = 0;
};

class LatencyWindow {
public:
    static constexpr int kCapacity = 8192;
    using Scratch = std::array<uint32_t, kCapacity>;

    explicit LatencyWindow(int64_t epochUs = 0) : epochUs_(epochUs) {}
    void setEpoch(int64_t epochUs) { epochUs_ = epochUs; }

    // The writer thread: one sample taken at nowUs (CLOCK_MONOTONIC).
    void add(int64_t nowUs, int64_t valueUs) {
        const uint64_t t = static_cast<uint64_t>(nowUs > epochUs_ ? (nowUs - epochUs_) / 1000 : 0);
        const uint64_t v = static_cast<uint64_t>(valueUs < 0           ? 0
                                                 : valueUs > kMaxValue ? kMaxValue
                                                                       : valueUs);
        const uint64_t n = count_.load(std::memory_order_relaxed);
        slots_[n % kCapacity].store((t << kValueBits) | v, std::memory_order_relaxed);
        count_.store(n + 1, std::memory_order_release);
    }

    // Any thread: nearest-rank percentiles of the samples taken in (nowUs - windowUs, nowUs].
    // `scratch` is the caller's, so this never allocates either.
    Percentiles percentiles(int64_t nowUs, int64_t windowUs, Scratch& scratch) const;

private:
    static constexpr int kValueBits = 24;
    static constexpr int64_t kMaxValue = (int64_t{1} << kValueBits) - 1;

    int64_t epochUs_;
    std::atomic<uint64_t> count_{0};
    std::array<std::atomic<uint64_t>, kCapacity> slots_{};
};

}  // namespace am::app
