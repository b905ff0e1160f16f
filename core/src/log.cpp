#include "core/log.h"

#include <atomic>
#include <cstdio>
#include <cstring>

namespace am {
namespace {
std::atomic<LogLevel> gLevel{LogLevel::Info};
constexpr const char* kNames[] = {"error", "warn", "info", "debug"};
}  // namespace

void setLogLevel(LogLevel level) {
    gLevel = level;
}

bool parseLogLevel(const char* name, LogLevel& level) {
    for (int i = 0; i < 4; ++i)
        if (std::strcmp(name, kNames[i]) == 0) {
            level = static_cast<LogLevel>(i);
            return true;
        }
    return false;
}

void log(LogLevel level, const char* format, ...) {
    if (level > gLevel.load(std::memory_order_relaxed)) return;
    char line[4096];  // room for a message quoting a 1 KiB URI or path and its reason
    va_list args;
    va_start(args, format);
    std::vsnprintf(line, sizeof line, format, args);
    va_end(args);
    std::fprintf(stderr, "avatar-mirror: %s: %s\n", kNames[static_cast<int>(level)], line);
}

}  // namespace am
