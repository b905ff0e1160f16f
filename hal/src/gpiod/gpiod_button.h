// The visitor's button on a GPIO line (libgpiod): edge events with the pull-up bias and
// active-low, debounced in software (Debouncer), Press and LongPress for the app.
//
// fd() is an epoll fd that becomes readable on a line edge and when the debouncer's next
// deadline comes (a timerfd), so a loop sleeping in poll(2) on it sees a long press while
// the button is still held. poll() does the work; it never blocks.
#pragma once

#include <memory>
#include <string>

#include "core/handles.h"
#include "debouncer.h"
#include "gpio_line.h"
#include "hal/button.h"

namespace am::hal {

class GpiodButton final : public Button {
public:
    GpiodButton(std::string uriText, GpioLineRequest request, const ButtonConfig& config);

    Status start() override;
    int fd() const override { return epollFd_.get(); }
    bool poll(ButtonEvent& event, uint64_t frame, int64_t nowUs) override;

private:
    void armTimer();

    const std::string uriText_;
    const GpioLineRequest request_;
    Debouncer debouncer_;
    std::unique_ptr<GpioLine> line_;
    UniqueFd epollFd_;
    UniqueFd timerFd_;
    int64_t armedUs_ = Debouncer::kNever;
};

}  // namespace am::hal
