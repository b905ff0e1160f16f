// The counts of avatar-mirror's last log line, "done: captured N, processed N, ...".
#pragma once

#include <cstdlib>
#include <string>

namespace am::test {

// The number after `key` in the log's "done:" line, or -1 when there is none.
inline long doneCount(const std::string& log, const std::string& key) {
    const size_t done = log.find("done: ");
    if (done == std::string::npos) return -1;
    const size_t at = log.find(" " + key + " ", done);
    return at == std::string::npos ? -1 : std::atol(log.c_str() + at + key.size() + 2);
}

}  // namespace am::test
