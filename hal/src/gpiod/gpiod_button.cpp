#include "gpiod_button.h"

#include <sys/epoll.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include "backends.h"
#include "core/clock.h"

namespace am::hal {

GpiodButton::GpiodButton(std::string uriText, GpioLineRequest request, const ButtonConfig& config)
    : uriText_(std::move(uriText)),
      request_(std::move(request)),
      debouncer_(config.debounceMs, config.longPressMs) {}

Status GpiodButton::start() {
    if (line_) return {};
    auto line = GpioLine::open(request_);
    if (!line) return fail("button " + uriText_ + ": " + line.error());
    const auto sysError = [&](const char* what) {
        return fail("button " + uriText_ + ": " + what + ": " + errnoText(errno));
    };
    timerFd_.reset(timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC));
    if (!timerFd_.isValid()) return sysError("timerfd_create");
    epollFd_.reset(epoll_create1(EPOLL_CLOEXEC));
    if (!epollFd_.isValid()) return sysError("epoll_create1");
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.fd = (*line)->fd();
    if (epoll_ctl(epollFd_.get(), EPOLL_CTL_ADD, ev.data.fd, &ev) < 0) return sysError("epoll_ctl");
    ev.data.fd = timerFd_.get();
    if (epoll_ctl(epollFd_.get(), EPOLL_CTL_ADD, timerFd_.get(), &ev) < 0)
        return sysError("epoll_ctl");

    const int level = (*line)->value();
    debouncer_.reset(level > 0, monotonicUs());
    line_ = std::move(*line);
    return {};
}

void GpiodButton::armTimer() {
    const int64_t due = debouncer_.deadlineUs();
    if (due == armedUs_) return;
    armedUs_ = due;
    itimerspec spec{};  // all zero disarms
    if (due != Debouncer::kNever) {
        const int64_t at = std::max<int64_t>(due, 1);
        spec.it_value.tv_sec = at / 1000000;
        spec.it_value.tv_nsec = (at % 1000000) * 1000;
    }
    timerfd_settime(timerFd_.get(), TFD_TIMER_ABSTIME, &spec, nullptr);
}

bool GpiodButton::poll(ButtonEvent& event, uint64_t, int64_t nowUs) {
    if (!line_) return false;
    GpioEdge edges[16];
    for (;;) {
        const int n = line_->read(edges, 16);
        if (n <= 0) break;  // an error here (line gone) leaves the button silent
        for (int i = 0; i < n; ++i) debouncer_.edge(edges[i].active, edges[i].timestampUs);
        if (n < 16) break;
    }
    debouncer_.advance(nowUs);
    uint64_t expirations = 0;
    if (::read(timerFd_.get(), &expirations, sizeof expirations) > 0) armedUs_ = Debouncer::kNever;
    armTimer();
    return debouncer_.next(event);
}

namespace {
Result<GpioBias> parseBias(const Uri& uri) {
    const auto it = uri.params.find("bias");
    if (it == uri.params.end() || it->second == "pull-up") return GpioBias::PullUp;
    if (it->second == "pull-down") return GpioBias::PullDown;
    if (it->second == "disabled") return GpioBias::Disabled;
    if (it->second == "as-is") return GpioBias::AsIs;
    return fail("button " + uri.text + ": bias='" + it->second +
                "' is not one of pull-up, pull-down, disabled, as-is");
}
}  // namespace

Result<std::unique_ptr<Button>> openGpiodButton(const Uri& uri, const ButtonConfig& config) {
    if (Status st = uri.onlyParams({"bias", "active_low"}); !st)
        return Error{"button: " + st.error()};
    const size_t colon = uri.path.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == uri.path.size())
        return fail("button " + uri.text + ": expected gpiod:CHIP:LINE, e.g. gpiod:gpiochip0:17");
    GpioLineRequest request;
    request.chip = uri.path.substr(0, colon);
    request.line = uri.path.substr(colon + 1);
    auto bias = parseBias(uri);
    if (!bias) return Error{bias.error()};
    request.bias = *bias;
    auto activeLow = uri.boolParam("active_low", true);
    if (!activeLow) return Error{"button: " + activeLow.error()};
    request.activeLow = *activeLow;
    return std::unique_ptr<Button>(
        std::make_unique<GpiodButton>(uri.text, std::move(request), config));
}

}  // namespace am::hal
