// The status file for technicians ([log] status = PATH, config/README.md): what the mirror
// is doing, as one JSON object, replaced atomically (written to PATH.tmp, then renamed) at
// most once a second by the main thread; `avatar-mirror --status` prints it readably.
#pragma once

#include <cstdio>
#include <string>

#include "app/latency.h"
#include "core/result.h"

namespace am::app {

// The stages whose timings are kept for a minute: per-stage times and the two end-to-end
// latencies (from the frame's capture time to its tracking result, and to its present()).
enum LatencyStage : int {
    kStageTrack,
    kStageDraw,
    kStagePresent,
    kStageCaptureToTrack,
    kStageCaptureToPresent,
    kStageCount
};
// The names in the status file (snake case) and the stats log line.
const char* stageKey(int stage);
const char* stageLabel(int stage);

struct StatusReport {
    const char* version = "";
    long pid = 0;
    int64_t writtenUnixMs = 0;  // wall clock: --status says how old the file is
    double uptimeS = 0;
    const char* state = "SEARCH";  // SEARCH, TRACK or LOST (the last processed frame's)
    long visitorsToday = 0;
    long visitorsTotal = 0;
    double fpsIn = 0, fpsProcessed = 0, fpsOut = 0;
    int windowS = 60;
    Percentiles latency[kStageCount];
    long captured = 0, processed = 0, rendered = 0, dropped = 0, corrupt = 0;
    const char* cameraUri = "";
    long cameraRestarts = 0, cameraStalls = 0, cameraReconnects = 0;
    const char* configPath = "";
    long reloads = 0, reloadFailures = 0;
};

// The report as JSON into buf (no allocation); the length, or 0 when it does not fit.
size_t formatStatusJson(const StatusReport& report, char* buf, size_t size);

// Writes PATH.tmp and renames it over PATH. The temporary's name is made once, so a write
// does not allocate. Errors name the file and the reason.
class StatusFile {
public:
    explicit StatusFile(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp") {}
    const std::string& path() const { return path_; }
    Status write(const char* data, size_t size) const;

private:
    std::string path_;
    std::string tmp_;
};

// Reads the status file at `path` and prints it readably to `out`. Returns the exit code:
// 0 when printed and fresh, 1 when it cannot be read or parsed (one line in `error`) or
// is stale (written more than staleS seconds ago: the mirror is not running or hangs;
// printed with a warning line).
int printStatus(const std::string& path, std::FILE* out, std::string& error, double staleS = 5);

}  // namespace am::app
