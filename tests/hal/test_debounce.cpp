// The button's debouncer with synthetic edge timestamps: what a press, a bounce, a glitch
// and a long press turn into. Times are in ms here and microseconds in the debouncer.
#include <gtest/gtest.h>

#include <vector>

#include "gpiod/debouncer.h"

namespace am::hal {
namespace {

constexpr int64_t ms(int64_t t) {
    return t * 1000;
}

std::vector<ButtonEvent> drain(Debouncer& d) {
    std::vector<ButtonEvent> out;
    ButtonEvent e;
    while (d.next(e)) out.push_back(e);
    return out;
}

using Events = std::vector<ButtonEvent>;
constexpr auto Press = ButtonEvent::Press;
constexpr auto LongPress = ButtonEvent::LongPress;

class DebounceTest : public ::testing::Test {
protected:
    DebounceTest() { d.reset(false, 0); }
    Debouncer d{30, 1500};
};

TEST_F(DebounceTest, CleanPressGivesOnePressAtRelease) {
    d.edge(true, ms(1000));
    d.advance(ms(1100));
    EXPECT_TRUE(drain(d).empty());  // still held: might become a long press
    EXPECT_TRUE(d.pressed());
    d.edge(false, ms(1200));
    EXPECT_EQ(drain(d), Events{Press});
    EXPECT_FALSE(d.pressed());
}

TEST_F(DebounceTest, BouncesOnPressAndReleaseGiveOnePress) {
    struct E {
        bool pressed;
        int64_t t;
    };
    for (E e : {E{true, 0}, E{false, 2}, E{true, 4}, E{false, 7}, E{true, 9}})
        d.edge(e.pressed, ms(1000 + e.t));
    d.advance(ms(1100));
    EXPECT_TRUE(d.pressed());
    EXPECT_TRUE(drain(d).empty());
    for (E e : {E{false, 0}, E{true, 1}, E{false, 3}, E{true, 6}})
        d.edge(e.pressed, ms(1300 + e.t));
    d.edge(false, ms(1310));
    d.advance(ms(1400));
    EXPECT_EQ(drain(d), Events{Press});
    EXPECT_FALSE(d.pressed());
}

TEST_F(DebounceTest, GlitchShorterThanTheWindowDoesNotLeaveTheButtonStuck) {
    d.edge(true, ms(1000));
    d.edge(false, ms(1005));  // within the window: taken as a bounce for now
    EXPECT_EQ(d.deadlineUs(), ms(1030));
    d.advance(ms(1029));
    EXPECT_TRUE(d.pressed());
    d.advance(ms(1030));  // the window ends with the line released
    EXPECT_FALSE(d.pressed());
    EXPECT_EQ(drain(d), Events{Press});
    // ...and the next press works normally.
    d.edge(true, ms(2000));
    d.edge(false, ms(2100));
    EXPECT_EQ(drain(d), Events{Press});
}

TEST_F(DebounceTest, LongPressFiresAtTheThresholdWhileHeldAndReleaseAddsNothing) {
    d.edge(true, ms(1000));
    EXPECT_EQ(d.deadlineUs(), ms(2500));
    d.advance(ms(2499));
    EXPECT_TRUE(drain(d).empty());
    d.advance(ms(2500));
    EXPECT_EQ(drain(d), Events{LongPress});
    EXPECT_EQ(d.deadlineUs(), Debouncer::kNever);
    d.edge(false, ms(4000));
    EXPECT_TRUE(drain(d).empty());
}

TEST_F(DebounceTest, LongPressIsDecidedByEdgeTimesNotByWhenPollHappens) {
    d.edge(true, ms(1000));
    d.edge(false, ms(2600));  // nobody advanced time in between
    EXPECT_EQ(drain(d), Events{LongPress});

    d.edge(true, ms(5000));
    d.edge(false, ms(6499));  // 1 ms short of a long press
    d.advance(ms(9000));
    EXPECT_EQ(drain(d), Events{Press});
}

TEST_F(DebounceTest, TwoQuickPressesAreTwoPresses) {
    d.edge(true, ms(1000));
    d.edge(false, ms(1100));
    d.edge(true, ms(1200));
    d.edge(false, ms(1300));
    EXPECT_EQ(drain(d), (Events{Press, Press}));
}

TEST_F(DebounceTest, ButtonHeldAtStartGivesNothingUntilReleased) {
    d.reset(true, ms(0));
    d.advance(ms(5000));  // no long press for a press we did not see begin
    d.edge(false, ms(6000));
    EXPECT_TRUE(drain(d).empty());
    d.edge(true, ms(7000));
    d.edge(false, ms(7100));
    EXPECT_EQ(drain(d), Events{Press});
}

TEST_F(DebounceTest, OutOfOrderTimestampsAreClampedNotTimeTravel) {
    d.edge(true, ms(1000));
    d.edge(false, ms(900));  // older than the press: taken at 1000, i.e. a bounce
    d.advance(ms(1030));
    EXPECT_EQ(drain(d), Events{Press});
}

TEST(Debounce, ZeroWindowAcceptsEveryEdge) {
    Debouncer d(0, 1500);
    d.reset(false, 0);
    d.edge(true, ms(1000));
    d.edge(false, ms(1001));
    d.edge(true, ms(1002));
    d.edge(false, ms(1003));
    EXPECT_EQ(drain(d), (Events{Press, Press}));
}

TEST(Debounce, ConfiguredWindowIsUsed) {
    Debouncer d(100, 1500);
    d.reset(false, 0);
    d.edge(true, ms(1000));
    d.edge(false, ms(1050));  // a bounce for a 100 ms window
    d.edge(true, ms(1060));
    d.edge(false, ms(1200));
    EXPECT_EQ(drain(d), Events{Press});
    EXPECT_FALSE(d.pressed());
}

TEST(Debounce, UnpolledEventsKeepTheNewestEight) {
    Debouncer d(0, 1500);
    d.reset(false, 0);
    for (int i = 0; i < 10; ++i) {
        d.edge(true, ms(1000 + 100 * i));
        d.edge(false, ms(1000 + 100 * i + (i == 9 ? 2000 : 10)));
    }
    const Events events = drain(d);
    ASSERT_EQ(events.size(), 8u);
    EXPECT_EQ(events.back(), LongPress);
}

}  // namespace
}  // namespace am::hal
