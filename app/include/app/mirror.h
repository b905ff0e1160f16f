// The appliance: camera -> tracker -> renderer -> display on three threads, joined by
// latest-wins rings, with the button, signals, systemd and statistics on the main thread.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "app/config.h"

namespace am::app {

struct RunLimits {
    long frames = 0;       // stop after this many processed frames (0: no limit)
    std::string trackCsv;  // empty: none
};

// Exit codes of the process.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitUsage = 2 };

// Configuration reload (SIGHUP): when `requested` is set the main loop clears it, calls
// `load` (the file read again with the command line's overrides) and applies the result,
// restarting only the stages whose keys changed; a failed load keeps the running
// configuration and logs its one line.
struct Reload {
    std::atomic<bool>* requested = nullptr;  // set by the signal handler; nullptr: no reload
    std::function<Result<Config>()> load;
    std::string path;  // the file, for the log and the status file
};

// Runs until the clip ends, the frame limit is reached, stop is set (a signal) or a fatal
// error; returns the process exit code. Errors are logged as one line each.
int runMirror(const Config& config, const RunLimits& limits, const std::atomic<bool>& stop,
              const Reload& reload = {});

}  // namespace am::app
