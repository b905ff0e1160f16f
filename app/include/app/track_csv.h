// --track-csv: one row per processed frame in the columns of ARCHITECTURE.md. Rows are
// formatted into a fixed buffer (no allocation per frame) and written through stdio.
#pragma once

#include <string>

#include "core/handles.h"
#include "core/result.h"
#include "vision/track_result.h"

namespace am::app {

class TrackCsv {
public:
    Status open(const std::string& path);
    // t_us counts from the first row's capture time.
    Status write(const vision::TrackResult& result);
    Status close();

    static std::string header();

private:
    UniqueFile file_;
    std::string path_;
    int64_t firstUs_ = -1;
};

}  // namespace am::app
