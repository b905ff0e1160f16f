#include "app/track_csv.h"

#include <cerrno>
#include <cstdio>

namespace am::app {

std::string TrackCsv::header() {
    return trackCsvHeader();
}

Status TrackCsv::open(const std::string& path) {
    path_ = path;
    file_ = UniqueFile(path.c_str(), "w");
    if (!file_.isValid()) return fail("track csv " + path + ": cannot write: " + errnoText(errno));
    std::fprintf(file_.get(), "%s\n", header().c_str());
    return {};
}

Status TrackCsv::write(const vision::TrackResult& r) {
    if (!file_.isValid()) return {};
    if (firstUs_ < 0) firstUs_ = r.captureUs;
    char row[2048];
    int n =
        std::snprintf(row, sizeof row, "%llu,%lld,%s", static_cast<unsigned long long>(r.sequence),
                      static_cast<long long>(r.captureUs - firstUs_), vision::toString(r.state));
    const bool tracked = r.state == vision::TrackState::Track;
    if (tracked) {
        const EulerDeg e = r.pose.euler();
        n += std::snprintf(row + n, sizeof row - n, ",%.3f,%.3f,%.3f,%.2f,%.2f,%.2f", e.yaw,
                           e.pitch, e.roll, r.pose.T.x(), r.pose.T.y(), r.pose.T.z());
    } else {
        n += std::snprintf(row + n, sizeof row - n, ",,,,,,");
    }
    for (const vision::FeaturePoint& p : r.features) {
        if (tracked && p.confidence > 0)
            n += std::snprintf(row + n, sizeof row - n, ",%.2f,%.2f", p.x, p.y);
        else
            n += std::snprintf(row + n, sizeof row - n, ",,");
    }
    row[n++] = '\n';
    // Flushed row by row, so that the file holds whole rows whenever the process ends.
    if (std::fwrite(row, 1, static_cast<size_t>(n), file_.get()) != static_cast<size_t>(n) ||
        std::fflush(file_.get()) != 0)
        return fail("track csv " + path_ + ": write failed: " + errnoText(errno));
    return {};
}

Status TrackCsv::close() {
    if (file_.close() != 0)
        return fail("track csv " + path_ + ": write failed: " + errnoText(errno));
    return {};
}

}  // namespace am::app
