// --track-csv: one row per processed frame in the columns of ARCHITECTURE.md. Rows are
// formatted into a fixed buffer (no allocation per frame) and written through stdio.
#pragma once

#include <cstdio>
#include <string>

#include "core/result.h"
#include "vision/track_result.h"

namespace am::app {

class TrackCsv {
public:
    TrackCsv() = default;
    TrackCsv(const TrackCsv&) = delete;
    TrackCsv& operator=(const TrackCsv&) = delete;
    ~TrackCsv() { (void)close(); }

    Status open(const std::string& path);
    // t_us counts from the first row's capture time.
    Status write(const vision::TrackResult& result);
    Status close();

    static std::string header();

private:
    FILE* file_ = nullptr;
    std::string path_;
    int64_t firstUs_ = -1;
};

}  // namespace am::app
