// One GPIO input line requested for edge events, over libgpiod v1 (Debian 12, Raspberry
// Pi OS bookworm: 1.6) or v2 (newer systems). Which one is chosen at configure time
// (AM_GPIOD_V2, from pkg-config's version); the #if lives in gpio_line.cpp alone.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/result.h"

namespace am::hal {

enum class GpioBias { PullUp, PullDown, Disabled, AsIs };

struct GpioLineRequest {
    std::string chip;  // "gpiochip0", "0", "/dev/gpiochip0" or a chip label ("pinctrl-rp1")
    std::string line;  // an offset ("17") or a line name ("GPIO17")
    bool activeLow = true;
    GpioBias bias = GpioBias::PullUp;
    std::string consumer = "avatar-mirror";
};

struct GpioEdge {
    bool active;          // the line's logical level after the edge (active-low applied)
    int64_t timestampUs;  // CLOCK_MONOTONIC
};

class GpioLine {
public:
    // Opens the chip and requests the line. Errors are one line without the URI prefix:
    // "cannot open /dev/gpiochip0: No such file or directory".
    static Result<std::unique_ptr<GpioLine>> open(const GpioLineRequest& request);
    ~GpioLine();
    GpioLine(const GpioLine&) = delete;
    GpioLine& operator=(const GpioLine&) = delete;

    // Readable when edge events are pending.
    int fd() const;
    // Reads up to `max` pending events without blocking; the count, or -errno.
    int read(GpioEdge* edges, int max);
    // The logical level now (1 active, 0 inactive), or -errno.
    int value();
    // What the log says: "/dev/gpiochip0 line 17".
    const std::string& name() const { return name_; }

    struct Impl;

private:
    explicit GpioLine(std::unique_ptr<Impl> impl, std::string name);
    std::unique_ptr<Impl> impl_;
    std::string name_;
};

}  // namespace am::hal
