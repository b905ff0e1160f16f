// The appliance: camera -> tracker -> renderer -> display on three threads, joined by
// latest-wins rings, with the button, signals, systemd and statistics on the main thread.
#pragma once

#include <atomic>
#include <string>

#include "app/config.h"

namespace am::app {

struct RunLimits {
    long frames = 0;         // stop after this many processed frames (0: no limit)
    std::string trackCsv;    // empty: none
};

// Exit codes of the process.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitUsage = 2 };

// Runs until the clip ends, the frame limit is reached, stop is set (a signal) or a fatal
// error; returns the process exit code. Errors are logged as one line each.
int runMirror(const Config& config, const RunLimits& limits, const std::atomic<bool>& stop);

}  // namespace am::app
