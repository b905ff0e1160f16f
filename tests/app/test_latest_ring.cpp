// The latest-wins ring under a concurrent producer and consumer (also run under TSan).
#include <gtest/gtest.h>

#include <thread>

#include "app/latest_ring.h"

namespace am::app {
namespace {

struct Payload {
    uint64_t sequence = 0;
    uint64_t check = 0;  // a function of sequence: a torn read would break it
    uint64_t words[14] = {};
};

TEST(LatestRing, ConsumerSeesTheNewestValueOnly) {
    LatestRing<int> ring;
    EXPECT_FALSE(ring.consume());
    ring.back() = 1;
    EXPECT_TRUE(ring.publish());
    ring.back() = 2;
    EXPECT_FALSE(ring.publish()) << "1 was never taken: it is dropped";
    ASSERT_TRUE(ring.consume());
    EXPECT_EQ(ring.front(), 2);
    EXPECT_FALSE(ring.consume()) << "nothing new since";
    ring.back() = 3;
    EXPECT_TRUE(ring.publish());
    ASSERT_TRUE(ring.consume());
    EXPECT_EQ(ring.front(), 3);
}

TEST(LatestRing, WaitConsumeTimesOutAndWakes) {
    LatestRing<int> ring;
    EXPECT_FALSE(ring.waitConsume(20));
    std::thread producer([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        ring.back() = 7;
        ring.publish();
    });
    bool got = false;
    for (int i = 0; i < 100 && !got; ++i) got = ring.waitConsume(100);
    producer.join();
    ASSERT_TRUE(got);
    EXPECT_EQ(ring.front(), 7);
}

TEST(LatestRing, ConcurrentProducerAndConsumerNeverTearOrGoBack) {
    LatestRing<Payload> ring;
    constexpr uint64_t kCount = 200000;
    std::atomic<bool> done{false};
    uint64_t published = 0, dropped = 0;
    std::thread producer([&] {
        for (uint64_t i = 1; i <= kCount; ++i) {
            Payload& p = ring.back();
            p.sequence = i;
            for (uint64_t& w : p.words) w = i * 2654435761u;
            p.check = i ^ 0x9e3779b97f4a7c15ull;
            if (!ring.publish()) ++dropped;
            ++published;
        }
        done = true;
        ring.wake();
    });
    uint64_t last = 0, received = 0, bad = 0;
    for (;;) {
        if (!ring.waitConsume(10)) {
            if (done && !ring.consume()) break;
            if (!done) continue;
        }
        const Payload& p = ring.front();
        if (p.check != (p.sequence ^ 0x9e3779b97f4a7c15ull)) ++bad;
        for (uint64_t w : p.words)
            if (w != p.sequence * 2654435761u) ++bad;
        if (p.sequence <= last) ++bad;  // never an older value, never the same one twice
        last = p.sequence;
        ++received;
    }
    producer.join();
    EXPECT_EQ(bad, 0u);
    EXPECT_EQ(last, kCount) << "the last value is always delivered";
    EXPECT_EQ(published, kCount);
    // Every value was either received or counted as dropped.
    EXPECT_EQ(received + dropped, kCount);
}

}  // namespace
}  // namespace am::app
