// The process log: one line per event on stderr, "avatar-mirror: LEVEL: message"; journald
// adds the time. Every module logs here (hal's devices included), so the level set from
// the configuration applies to all of them. Thread-safe: a line is written with one call.
#pragma once

#include <cstdarg>

namespace am {

enum class LogLevel { Error = 0, Warn = 1, Info = 2, Debug = 3 };

void setLogLevel(LogLevel level);
bool parseLogLevel(const char* name, LogLevel& level);
void log(LogLevel level, const char* format, ...) __attribute__((format(printf, 2, 3)));

}  // namespace am
