// libgpiod v1 and v2 behind GpioLine. This build host has 1.6 only: the v2 branch is
// written against the v2 API (gpiod.h of libgpiod 2.x) but compiled only where
// pkg-config reports libgpiod >= 2.
#include "gpio_line.h"

#include <dirent.h>
#include <gpiod.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <vector>

#include "core/clock.h"

namespace am::hal {
namespace {

std::string openError(const std::string& path, int error) {
    std::string msg = "cannot open " + path + ": " + errnoText(error);
    if (error == EACCES || error == EPERM) msg += " (add the user to group 'gpio')";
    if (error == ENOENT) msg += " (no such GPIO chip: see gpiodetect; access needs group 'gpio')";
    if (error == ENOTTY || error == ENODEV || error == EINVAL) msg = path + " is not a GPIO chip";
    return msg;
}

bool isNumber(const std::string& s, unsigned* value) {
    if (s.empty()) return false;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
    return ec == std::errc() && end == s.data() + s.size();
}

// The chip's path for a path, a number or a name; empty for a label (searched later).
std::string chipPath(const std::string& chip) {
    unsigned n = 0;
    if (!chip.empty() && chip[0] == '/') return chip;
    if (isNumber(chip, &n)) return "/dev/gpiochip" + chip;
    if (chip.rfind("gpiochip", 0) == 0) return "/dev/" + chip;
    return {};
}

std::vector<std::string> allChips() {
    std::vector<std::string> paths;
    if (DIR* dir = opendir("/dev")) {
        while (dirent* e = readdir(dir))
            if (std::strncmp(e->d_name, "gpiochip", 8) == 0)
                paths.push_back(std::string("/dev/") + e->d_name);
        closedir(dir);
    }
    return paths;
}

// Events timestamps: the kernel's uAPI v1 stamped CLOCK_REALTIME before Linux 5.7. A stamp
// far from CLOCK_MONOTONIC is replaced by the time it was read.
int64_t monotonicOr(int64_t stampUs) {
    const int64_t now = monotonicUs();
    return (stampUs > now + 1000000 || stampUs < now - 60000000) ? now : stampUs;
}

}  // namespace

#ifndef AM_GPIOD_V2
// ---------------------------------------------------------------------------- libgpiod v1

struct GpioLine::Impl {
    gpiod_chip* chip = nullptr;
    gpiod_line* line = nullptr;
    ~Impl() {
        if (line) gpiod_line_release(line);
        if (chip) gpiod_chip_close(chip);
    }
};

namespace {
gpiod_chip* openChip(const std::string& spec, std::string* path, std::string* error) {
    *path = chipPath(spec);
    if (!path->empty()) {
        gpiod_chip* chip = gpiod_chip_open(path->c_str());
        if (!chip) *error = openError(*path, errno);
        return chip;
    }
    for (const std::string& p : allChips()) {
        if (gpiod_chip* chip = gpiod_chip_open(p.c_str())) {
            if (spec == gpiod_chip_label(chip)) {
                *path = p;
                return chip;
            }
            gpiod_chip_close(chip);
        }
    }
    *error = "no GPIO chip labelled '" + spec + "'";
    return nullptr;
}
}  // namespace

Result<std::unique_ptr<GpioLine>> GpioLine::open(const GpioLineRequest& req) {
    auto impl = std::make_unique<Impl>();
    std::string path, error;
    impl->chip = openChip(req.chip, &path, &error);
    if (!impl->chip) return fail(error);

    unsigned offset = 0;
    if (isNumber(req.line, &offset)) {
        const unsigned count = gpiod_chip_num_lines(impl->chip);
        if (offset >= count)
            return fail(path + " has no line " + req.line + " (it has " + std::to_string(count) +
                        " lines)");
        impl->line = gpiod_chip_get_line(impl->chip, offset);
    } else {
        impl->line = gpiod_chip_find_line(impl->chip, req.line.c_str());
        if (!impl->line) return fail(path + " has no line named '" + req.line + "'");
    }
    if (!impl->line)
        return fail("cannot get line " + req.line + " of " + path + ": " + errnoText(errno));
    const std::string name = path + " line " + req.line;

    gpiod_line_request_config config{};
    config.consumer = req.consumer.c_str();
    config.request_type = GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES;
    config.flags = req.activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    switch (req.bias) {
        case GpioBias::PullUp:
            config.flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP;
            break;
        case GpioBias::PullDown:
            config.flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN;
            break;
        case GpioBias::Disabled:
            config.flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE;
            break;
        case GpioBias::AsIs:
            break;
    }
    if (gpiod_line_request(impl->line, &config, 0) < 0) {
        const int e = errno;
        const char* user = e == EBUSY ? gpiod_line_consumer(impl->line) : nullptr;
        impl->line = nullptr;  // not requested: nothing to release
        if (e == EBUSY)
            return fail(name + " is busy (used by '" + std::string(user ? user : "?") + "')");
        return fail("cannot request " + name + " for edge events: " + errnoText(e));
    }
    return std::unique_ptr<GpioLine>(new GpioLine(std::move(impl), name));
}

int GpioLine::fd() const {
    return gpiod_line_event_get_fd(impl_->line);
}

int GpioLine::read(GpioEdge* edges, int max) {
    int n = 0;
    while (n < max) {
        const timespec zero{0, 0};
        const int ready = gpiod_line_event_wait(impl_->line, &zero);
        if (ready < 0) return -errno;
        if (ready == 0) break;
        gpiod_line_event events[16];
        const int want = std::min(max - n, 16);
        const int got = gpiod_line_event_read_multiple(impl_->line, events, want);
        if (got < 0) return -errno;
        for (int i = 0; i < got; ++i) {
            edges[n++] = {
                events[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE,
                monotonicOr(int64_t{events[i].ts.tv_sec} * 1000000 + events[i].ts.tv_nsec / 1000)};
        }
        if (got < want) break;
    }
    return n;
}

int GpioLine::value() {
    const int v = gpiod_line_get_value(impl_->line);
    return v < 0 ? -errno : v;
}

#else
// ---------------------------------------------------------------------------- libgpiod v2

struct GpioLine::Impl {
    gpiod_chip* chip = nullptr;
    gpiod_line_request* request = nullptr;
    gpiod_edge_event_buffer* buffer = nullptr;
    unsigned offset = 0;
    ~Impl() {
        if (buffer) gpiod_edge_event_buffer_free(buffer);
        if (request) gpiod_line_request_release(request);
        if (chip) gpiod_chip_close(chip);
    }
};

namespace {
std::string chipLabel(gpiod_chip* chip) {
    std::string label;
    if (gpiod_chip_info* info = gpiod_chip_get_info(chip)) {
        label = gpiod_chip_info_get_label(info);
        gpiod_chip_info_free(info);
    }
    return label;
}

size_t chipLines(gpiod_chip* chip) {
    size_t n = 0;
    if (gpiod_chip_info* info = gpiod_chip_get_info(chip)) {
        n = gpiod_chip_info_get_num_lines(info);
        gpiod_chip_info_free(info);
    }
    return n;
}

gpiod_chip* openChip(const std::string& spec, std::string* path, std::string* error) {
    *path = chipPath(spec);
    if (!path->empty()) {
        gpiod_chip* chip = gpiod_chip_open(path->c_str());
        if (!chip) *error = openError(*path, errno);
        return chip;
    }
    for (const std::string& p : allChips()) {
        if (gpiod_chip* chip = gpiod_chip_open(p.c_str())) {
            if (chipLabel(chip) == spec) {
                *path = p;
                return chip;
            }
            gpiod_chip_close(chip);
        }
    }
    *error = "no GPIO chip labelled '" + spec + "'";
    return nullptr;
}

// RAII for the three v2 configuration objects.
struct RequestObjects {
    gpiod_line_settings* settings = gpiod_line_settings_new();
    gpiod_line_config* lineConfig = gpiod_line_config_new();
    gpiod_request_config* requestConfig = gpiod_request_config_new();
    ~RequestObjects() {
        if (requestConfig) gpiod_request_config_free(requestConfig);
        if (lineConfig) gpiod_line_config_free(lineConfig);
        if (settings) gpiod_line_settings_free(settings);
    }
    bool ok() const { return settings && lineConfig && requestConfig; }
};
}  // namespace

Result<std::unique_ptr<GpioLine>> GpioLine::open(const GpioLineRequest& req) {
    auto impl = std::make_unique<Impl>();
    std::string path, error;
    impl->chip = openChip(req.chip, &path, &error);
    if (!impl->chip) return fail(error);

    unsigned offset = 0;
    if (isNumber(req.line, &offset)) {
        const size_t count = chipLines(impl->chip);
        if (offset >= count)
            return fail(path + " has no line " + req.line + " (it has " + std::to_string(count) +
                        " lines)");
    } else {
        const int found = gpiod_chip_get_line_offset_from_name(impl->chip, req.line.c_str());
        if (found < 0) return fail(path + " has no line named '" + req.line + "'");
        offset = static_cast<unsigned>(found);
    }
    impl->offset = offset;
    const std::string name = path + " line " + req.line;

    RequestObjects objects;
    if (!objects.ok()) return fail("cannot configure " + name + ": out of memory");
    gpiod_line_settings_set_direction(objects.settings, GPIOD_LINE_DIRECTION_INPUT);
    gpiod_line_settings_set_edge_detection(objects.settings, GPIOD_LINE_EDGE_BOTH);
    gpiod_line_settings_set_active_low(objects.settings, req.activeLow);
    gpiod_line_settings_set_event_clock(objects.settings, GPIOD_LINE_CLOCK_MONOTONIC);
    switch (req.bias) {
        case GpioBias::PullUp:
            gpiod_line_settings_set_bias(objects.settings, GPIOD_LINE_BIAS_PULL_UP);
            break;
        case GpioBias::PullDown:
            gpiod_line_settings_set_bias(objects.settings, GPIOD_LINE_BIAS_PULL_DOWN);
            break;
        case GpioBias::Disabled:
            gpiod_line_settings_set_bias(objects.settings, GPIOD_LINE_BIAS_DISABLED);
            break;
        case GpioBias::AsIs:
            gpiod_line_settings_set_bias(objects.settings, GPIOD_LINE_BIAS_AS_IS);
            break;
    }
    if (gpiod_line_config_add_line_settings(objects.lineConfig, &offset, 1, objects.settings) < 0)
        return fail("cannot configure " + name + ": " + errnoText(errno));
    gpiod_request_config_set_consumer(objects.requestConfig, req.consumer.c_str());

    impl->request = gpiod_chip_request_lines(impl->chip, objects.requestConfig, objects.lineConfig);
    if (!impl->request) {
        const int e = errno;
        if (e == EBUSY) {
            std::string user = "?";
            if (gpiod_line_info* info = gpiod_chip_get_line_info(impl->chip, offset)) {
                if (const char* c = gpiod_line_info_get_consumer(info)) user = c;
                gpiod_line_info_free(info);
            }
            return fail(name + " is busy (used by '" + user + "')");
        }
        return fail("cannot request " + name + " for edge events: " + errnoText(e));
    }
    impl->buffer = gpiod_edge_event_buffer_new(16);
    if (!impl->buffer) return fail("cannot allocate the edge event buffer for " + name);
    return std::unique_ptr<GpioLine>(new GpioLine(std::move(impl), name));
}

int GpioLine::fd() const {
    return gpiod_line_request_get_fd(impl_->request);
}

int GpioLine::read(GpioEdge* edges, int max) {
    int n = 0;
    while (n < max) {
        const int ready = gpiod_line_request_wait_edge_events(impl_->request, 0);
        if (ready < 0) return -errno;
        if (ready == 0) break;
        const int want = std::min(max - n, 16);
        const int got = gpiod_line_request_read_edge_events(impl_->request, impl_->buffer,
                                                            static_cast<size_t>(want));
        if (got < 0) return -errno;
        for (int i = 0; i < got; ++i) {
            gpiod_edge_event* e =
                gpiod_edge_event_buffer_get_event(impl_->buffer, static_cast<unsigned long>(i));
            edges[n++] = {
                gpiod_edge_event_get_event_type(e) == GPIOD_EDGE_EVENT_RISING_EDGE,
                monotonicOr(static_cast<int64_t>(gpiod_edge_event_get_timestamp_ns(e) / 1000))};
        }
        if (got < want) break;
    }
    return n;
}

int GpioLine::value() {
    const int v = static_cast<int>(gpiod_line_request_get_value(impl_->request, impl_->offset));
    return v < 0 ? -errno : v;
}

#endif

GpioLine::GpioLine(std::unique_ptr<Impl> impl, std::string name)
    : impl_(std::move(impl)), name_(std::move(name)) {}

GpioLine::~GpioLine() = default;

}  // namespace am::hal
