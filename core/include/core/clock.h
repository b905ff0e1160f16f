#pragma once

#include <cstdint>
#include <ctime>

namespace am {

// CLOCK_MONOTONIC in microseconds: the clock of Frame::timestampUs and of all latency figures.
inline int64_t monotonicUs() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

}  // namespace am
