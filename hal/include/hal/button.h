// Button: the visitor's "re-initialise" button. Events come through poll(); fd() is
// readable when a real button may have events, so the app's loop can sleep in poll(2).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/result.h"

namespace am::hal {

struct ButtonConfig {
    int debounceMs = 30;     // edges closer than this to the last accepted one are bounces
    int longPressMs = 1500;  // held at least this long: a long press
};

enum class ButtonEvent {
    Press,      // re-initialise the face template
    LongPress,  // restart the camera
};

class Button {
public:
    virtual ~Button() = default;
    virtual Status start() = 0;
    // A pollable fd (POLLIN when events may be pending), or -1 for buttons that have none.
    virtual int fd() const { return -1; }
    // The next event due, if any. `frame` is the number of frames the app has processed,
    // which scripted buttons press by; nowUs is CLOCK_MONOTONIC.
    virtual bool poll(ButtonEvent& event, uint64_t frame, int64_t nowUs) = 0;
};

// gpiod:CHIP:LINE, script:F1,F2,..., none.
Result<std::unique_ptr<Button>> openButton(const std::string& uri, const ButtonConfig& config);

}  // namespace am::hal
