// LatestRing: a lock-free single-producer/single-consumer hand-over of the newest value.
//
// Three preallocated slots (a triple buffer): the producer fills back() and publish()es
// it; the consumer's consume() takes the newest published slot as front(). The producer
// never waits and never blocks on the consumer; a value published before the consumer
// took the previous one replaces it (publish() says so: a dropped frame). So a slow stage
// drops frames instead of building a queue, and nothing is allocated once running.
//
// The consumer may sleep in waitConsume(); the producer wakes it through a futex, which
// is a non-blocking system call for the waker.
#pragma once

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <ctime>

namespace am::app {

template <class T>
class LatestRing {
public:
    // The producer's slot: fill it, then publish(). Only the producer thread touches it.
    T& back() { return slots_[back_]; }

    // Makes back() the newest value. Returns false when it replaced a value that the
    // consumer never took (that value is now in back(), to be overwritten or cleared).
    bool publish() {
        const uint32_t previous = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
        back_ = previous & kIndexMask;
        sequence_.fetch_add(1, std::memory_order_release);
        syscall(SYS_futex, reinterpret_cast<uint32_t*>(&sequence_), FUTEX_WAKE_PRIVATE, 1, nullptr,
                nullptr, 0);
        return (previous & kFresh) == 0;
    }

    // Takes the newest published value into front(), if there is one since the last call.
    bool consume() {
        if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
        const uint32_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
        front_ = previous & kIndexMask;
        return true;
    }

    // consume(), sleeping up to timeoutMs for a value to be published. Returns false on
    // a time-out or a wake(); callers loop and check their stop condition.
    bool waitConsume(int timeoutMs) {
        const uint32_t seen = sequence_.load(std::memory_order_acquire);
        if (consume()) return true;
        if (timeoutMs <= 0) return false;
        timespec timeout{timeoutMs / 1000, (timeoutMs % 1000) * 1000000L};
        syscall(SYS_futex, reinterpret_cast<uint32_t*>(&sequence_), FUTEX_WAIT_PRIVATE, seen,
                &timeout, nullptr, 0);
        return consume();
    }

    // Wakes a consumer sleeping in waitConsume() without publishing (for shutdown).
    void wake() {
        sequence_.fetch_add(1, std::memory_order_release);
        syscall(SYS_futex, reinterpret_cast<uint32_t*>(&sequence_), FUTEX_WAKE_PRIVATE, 1, nullptr,
                nullptr, 0);
    }

    // The consumer's slot: valid after consume() returned true; only the consumer touches it.
    T& front() { return slots_[front_]; }

private:
    static constexpr uint32_t kIndexMask = 3;
    static constexpr uint32_t kFresh = 4;
    static_assert(sizeof(std::atomic<uint32_t>) == sizeof(uint32_t));

    T slots_[3]{};
    uint32_t back_ = 0;                  // producer only
    uint32_t front_ = 1;                 // consumer only
    std::atomic<uint32_t> middle_{2};    // shared: index | kFresh
    std::atomic<uint32_t> sequence_{0};  // futex word: bumped on each publish
};

}  // namespace am::app
