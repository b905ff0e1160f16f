#include "app/latency.h"

#include <algorithm>

namespace am::app {

Percentiles LatencyWindow::percentiles(int64_t nowUs, int64_t windowUs, Scratch& scratch) const {
    const uint64_t count = count_.load(std::memory_order_acquire);
    const uint64_t held = std::min<uint64_t>(count, kCapacity);
    const int64_t nowMs = (nowUs - epochUs_) / 1000;
    const int64_t fromMs = nowMs - windowUs / 1000;
    size_t n = 0;
    for (uint64_t i = 0; i < held; ++i) {
        const uint64_t packed = slots_[i].load(std::memory_order_relaxed);
        const int64_t t = static_cast<int64_t>(packed >> kValueBits);
        // A slot written before the first sample (all zero) has t = 0 and is counted only
        // when it is in the window; the writer fills slots in order, so `held` bounds that.
        if (t <= fromMs || t > nowMs) continue;
        scratch[n++] = static_cast<uint32_t>(packed & static_cast<uint64_t>(kMaxValue));
    }
    Percentiles p;
    p.samples = static_cast<long>(n);
    if (n == 0) return p;
    auto rank = [&](double q) {
        // Nearest rank: the smallest value with at least q of the samples at or below it.
        size_t k = static_cast<size_t>(q * static_cast<double>(n) + 0.999999);
        k = std::clamp<size_t>(k, 1, n) - 1;
        std::nth_element(scratch.begin(), scratch.begin() + static_cast<long>(k),
                         scratch.begin() + static_cast<long>(n));
        return scratch[k] / 1000.0;
    };
    p.p50Ms = rank(0.50);
    p.p95Ms = rank(0.95);
    p.p99Ms = rank(0.99);
    return p;
}

}  // namespace am::app
