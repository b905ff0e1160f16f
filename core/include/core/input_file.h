// Files a program reads whole (configurations, scenarios, CSVs, the status file): refused
// unless they are regular files, and read only up to a bound, so that /dev/zero, a FIFO or
// a directory given as a file is one line naming the file and the reason, never a hang.
#pragma once

#include <cstddef>
#include <string>

#include "core/result.h"

namespace am {

// Success when `path` is a regular file (symbolic links followed), else an error
// "PATH: cannot open: REASON" or "PATH: not a regular file (a directory)".
Status checkRegularFile(const std::string& path);

// The whole content of the regular file `path`, failing when it holds more than maxBytes
// ("PATH: larger than 1 MiB").
Result<std::string> readRegularFile(const std::string& path, size_t maxBytes);

// "1 MiB", "64 KiB", "100 bytes": a bound for messages.
std::string formatBytes(size_t bytes);

}  // namespace am
