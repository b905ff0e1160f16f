// Button debouncing as a pure state machine: edge timestamps in, Press / LongPress out.
// No clock, no I/O, so every rule below is tested with synthetic timestamps
// (tests/hal/test_debounce.cpp).
//
// Rules (times in microseconds, CLOCK_MONOTONIC in the real button):
// - An edge closer than debounce to the last accepted transition is a bounce and ignored;
//   if the raw level still differs from the accepted one when that window ends, the
//   level is accepted then (so a bounce can never leave the button stuck).
// - Pressed for at least longPress: one LongPress, due at press + longPress whether or not
//   the button has been released by then; its release gives nothing more.
// - Released earlier: one Press, at the release.
// - A button already held when the debouncer starts gives nothing until it is released.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "hal/button.h"

namespace am::hal {

class Debouncer {
public:
    static constexpr int64_t kNever = std::numeric_limits<int64_t>::max();

    Debouncer(int debounceMs, int longPressMs);

    // Starts over with the line at `pressed` at time nowUs.
    void reset(bool pressed, int64_t nowUs);
    // The raw line became `pressed` (true: active) at tUs. Edges must come in time order;
    // an older timestamp is taken as tUs of the previous edge.
    void edge(bool pressed, int64_t tUs);
    // Time has reached nowUs with no further edge: makes due events (long press, the end of
    // a bounce window) happen.
    void advance(int64_t nowUs);
    // The oldest event not yet taken.
    bool next(ButtonEvent& event);

    // The time at which advance() may make something happen, or kNever: for a timer.
    int64_t deadlineUs() const;
    bool pressed() const { return stable_; }
    int pending() const { return count_; }

private:
    void accept(bool pressed, int64_t tUs);
    void push(ButtonEvent event);

    const int64_t debounceUs_;
    const int64_t longPressUs_;
    bool stable_ = false;   // the debounced level
    bool raw_ = false;      // the line's last reported level
    bool longDone_ = true;  // this press has given its event already (or must give none)
    int64_t acceptedUs_ = std::numeric_limits<int64_t>::min() / 2;
    int64_t pressUs_ = 0;
    int64_t lastUs_ = std::numeric_limits<int64_t>::min() / 2;

    // A small FIFO: more than a few events between two polls means nobody is polling.
    std::array<ButtonEvent, 8> queue_{};
    int head_ = 0;
    int count_ = 0;
};

}  // namespace am::hal
