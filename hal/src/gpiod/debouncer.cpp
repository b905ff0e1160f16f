#include "debouncer.h"

#include <algorithm>

namespace am::hal {

Debouncer::Debouncer(int debounceMs, int longPressMs)
    : debounceUs_(int64_t{std::max(0, debounceMs)} * 1000),
      longPressUs_(int64_t{std::max(1, longPressMs)} * 1000) {}

void Debouncer::reset(bool pressed, int64_t nowUs) {
    stable_ = raw_ = pressed;
    longDone_ = true;  // a press we did not see begin gives no event
    acceptedUs_ = nowUs;
    pressUs_ = nowUs;
    lastUs_ = nowUs;
    head_ = count_ = 0;
}

void Debouncer::push(ButtonEvent event) {
    if (count_ == static_cast<int>(queue_.size())) {  // full: drop the oldest
        head_ = (head_ + 1) % static_cast<int>(queue_.size());
        --count_;
    }
    queue_[(head_ + count_) % static_cast<int>(queue_.size())] = event;
    ++count_;
}

bool Debouncer::next(ButtonEvent& event) {
    if (count_ == 0) return false;
    event = queue_[head_];
    head_ = (head_ + 1) % static_cast<int>(queue_.size());
    --count_;
    return true;
}

void Debouncer::accept(bool pressed, int64_t tUs) {
    stable_ = pressed;
    acceptedUs_ = tUs;
    if (pressed) {
        pressUs_ = tUs;
        longDone_ = false;
    } else if (!longDone_) {
        push(tUs - pressUs_ >= longPressUs_ ? ButtonEvent::LongPress : ButtonEvent::Press);
        longDone_ = true;
    }
}

int64_t Debouncer::deadlineUs() const {
    int64_t t = kNever;
    if (raw_ != stable_) t = std::min(t, acceptedUs_ + debounceUs_);
    if (stable_ && !longDone_) t = std::min(t, pressUs_ + longPressUs_);
    return t;
}

void Debouncer::advance(int64_t nowUs) {
    // Process due deadlines in time order: the end of a bounce window may release the
    // button before its long-press time comes.
    for (;;) {
        const int64_t settle = raw_ != stable_ ? acceptedUs_ + debounceUs_ : kNever;
        const int64_t longAt = stable_ && !longDone_ ? pressUs_ + longPressUs_ : kNever;
        const int64_t due = std::min(settle, longAt);
        if (due == kNever || due > nowUs) return;
        if (settle <= longAt) {
            accept(raw_, settle);
        } else {
            push(ButtonEvent::LongPress);
            longDone_ = true;
        }
    }
}

void Debouncer::edge(bool pressed, int64_t tUs) {
    tUs = std::max(tUs, lastUs_);
    lastUs_ = tUs;
    advance(tUs);
    raw_ = pressed;
    if (tUs - acceptedUs_ < debounceUs_) return;  // a bounce; settled by advance() later
    if (pressed != stable_) accept(pressed, tUs);
}

}  // namespace am::hal
