#include "track_eval.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

#include "core/input_file.h"

namespace am::tool {
namespace {

constexpr int kPoseColumns = 9;  // frame,t_us,state,yaw,pitch,roll,tx,ty,tz

std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> cells;
    size_t start = 0;
    for (;;) {
        const size_t comma = line.find(',', start);
        cells.push_back(line.substr(start, comma - start));
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return cells;
}

bool parseNumber(const std::string& text, double& out) {
    if (text.empty()) return false;
    char* end = nullptr;
    errno = 0;
    out = std::strtod(text.c_str(), &end);
    return errno == 0 && end == text.c_str() + text.size() && std::isfinite(out);
}

double wrapDeg(double a) {
    while (a > 180) a -= 360;
    while (a < -180) a += 360;
    return a;
}

}  // namespace

Result<std::vector<TrackRow>> readTrackCsv(const std::string& path) {
    // A row is about 300 bytes: the bound is some 1.5 million frames, 14 hours at 30 fps.
    constexpr size_t kMaxCsvBytes = size_t{512} << 20;
    auto text = readRegularFile(path, kMaxCsvBytes);
    if (!text) return Error{text.error()};
    std::istringstream in(std::move(*text));
    std::string line;
    if (!std::getline(in, line)) return fail(path + ": empty file (expected a track CSV header)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<std::string> header = splitCsv(line);
    const std::vector<std::string> expected = splitCsv(trackCsvHeader());
    for (size_t i = 0; i < expected.size(); ++i) {
        if (i >= header.size() || header[i] != expected[i])
            return fail(path + ":1: column " + std::to_string(i + 1) + " is '" +
                        (i < header.size() ? header[i] : std::string()) + "', expected '" +
                        expected[i] + "' (the --track-csv columns)");
    }
    if (header.size() != expected.size())
        return fail(path + ":1: " + std::to_string(header.size()) + " columns, expected " +
                    std::to_string(expected.size()));

    std::vector<TrackRow> rows;
    long lineNo = 1;
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) continue;
        const std::vector<std::string> cells = splitCsv(line);
        const std::string where = path + ":" + std::to_string(lineNo) + ": ";
        if (cells.size() != expected.size())
            return fail(where + std::to_string(cells.size()) + " columns, expected " +
                        std::to_string(expected.size()));
        TrackRow row;
        double v = 0;
        if (!parseNumber(cells[0], v) || v < 0 || v != std::floor(v))
            return fail(where + "frame '" + cells[0] + "' is not a frame number");
        row.frame = static_cast<long>(v);
        if (!parseNumber(cells[1], v))
            return fail(where + "t_us '" + cells[1] + "' is not a number");
        row.tUs = static_cast<long long>(v);
        row.state = cells[2];
        if (row.state != "SEARCH" && row.state != "TRACK" && row.state != "LOST")
            return fail(where + "state '" + row.state + "' is not SEARCH, TRACK or LOST");
        double p[6];
        int filled = 0;
        for (int i = 0; i < 6; ++i) {
            const std::string& c = cells[static_cast<size_t>(3 + i)];
            if (c.empty()) continue;
            if (!parseNumber(c, p[i]))
                return fail(where + expected[static_cast<size_t>(3 + i)] + " '" + c +
                            "' is not a number");
            ++filled;
        }
        if (filled != 0 && filled != 6) return fail(where + "pose columns partly empty");
        if (row.state == "TRACK" && filled != 6) return fail(where + "TRACK without a pose");
        if (filled == 6) row.pose = Pose::fromEuler({p[0], p[1], p[2]}, Vec3(p[3], p[4], p[5]));
        for (int k = 0; k < kFeatureCount; ++k) {
            const std::string& cx = cells[static_cast<size_t>(kPoseColumns + 2 * k)];
            const std::string& cy = cells[static_cast<size_t>(kPoseColumns + 2 * k + 1)];
            if (cx.empty() && cy.empty()) continue;
            double x = 0, y = 0;
            if (!parseNumber(cx, x) || !parseNumber(cy, y))
                return fail(where + std::string(kFeatureNames[static_cast<size_t>(k)]) +
                            " is not a pair of numbers");
            row.points[static_cast<size_t>(k)] = std::array<double, 2>{x, y};
        }
        rows.push_back(std::move(row));
    }
    return rows;
}

Result<EvalReport> evaluate(const std::vector<TrackRow>& track, const std::vector<TrackRow>& truth,
                            EvalMode mode) {
    EvalReport r;
    r.truthFrames = static_cast<long>(truth.size());
    r.trackFrames = static_cast<long>(track.size());
    std::map<long, const TrackRow*> byFrame;
    for (const TrackRow& row : track) byFrame[row.frame] = &row;

    struct Pair {
        const TrackRow* truth;
        const TrackRow* track;  // null when the tracker has no row for this frame
    };
    std::vector<Pair> inView;
    for (const TrackRow& t : truth) {
        if (t.state != "TRACK") continue;
        auto it = byFrame.find(t.frame);
        inView.push_back({&t, it == byFrame.end() ? nullptr : it->second});
    }
    r.inViewFrames = static_cast<long>(inView.size());
    if (inView.empty()) return fail("truth: no frame has the face in view (state TRACK)");

    // The reference: the first frame both call TRACK.
    const Pair* ref = nullptr;
    for (const Pair& p : inView)
        if (p.track && p.track->state == "TRACK") {
            ref = &p;
            break;
        }
    const double t0 = static_cast<double>(inView.front().truth->tUs) * 1e-6;

    std::vector<AngleErrors> errors;
    Vec3 tSum = Vec3::Zero();
    double pxSum = 0, nmeSum = 0;
    const int rEye = static_cast<int>(Feature::REyeOuter),
              lEye = static_cast<int>(Feature::LEyeOuter);
    for (const Pair& p : inView) {
        SeriesPoint s;
        s.tS = static_cast<double>(p.truth->tUs) * 1e-6 - t0;
        const bool tracked = p.track && p.track->state == "TRACK";
        if (p.track && p.track->state == "LOST") ++r.lostFrames;
        if (ref) {
            const bool absolute = mode == EvalMode::Absolute;
            const Pose& truth0 = *ref->truth->pose;
            const Pose relTruth = absolute ? *p.truth->pose
                                           : Pose{p.truth->pose->R * truth0.R.transpose(),
                                                  p.truth->pose->T - truth0.T};
            s.truth = relTruth.euler();
            if (tracked) {
                const Pose& est0 = *ref->track->pose;
                const Pose relEst = absolute ? *p.track->pose
                                             : Pose{p.track->pose->R * est0.R.transpose(),
                                                    p.track->pose->T - est0.T};
                s.estimate = relEst.euler();
                s.tracked = true;
                AngleErrors e{std::abs(wrapDeg(s.estimate.yaw - s.truth.yaw)),
                              std::abs(wrapDeg(s.estimate.pitch - s.truth.pitch)),
                              std::abs(wrapDeg(s.estimate.roll - s.truth.roll))};
                errors.push_back(e);
                r.mae.yaw += e.yaw;
                r.mae.pitch += e.pitch;
                r.mae.roll += e.roll;
                r.maxError.yaw = std::max(r.maxError.yaw, e.yaw);
                r.maxError.pitch = std::max(r.maxError.pitch, e.pitch);
                r.maxError.roll = std::max(r.maxError.roll, e.roll);
                tSum += (relEst.T - relTruth.T).cwiseAbs();
            }
        }
        if (tracked) {
            const auto& tp = p.truth->points;
            double eyes = 0;
            if (tp[rEye] && tp[lEye])
                eyes = std::hypot((*tp[rEye])[0] - (*tp[lEye])[0], (*tp[rEye])[1] - (*tp[lEye])[1]);
            for (size_t k = 0; k < tp.size(); ++k) {
                const auto& a = tp[k];
                const auto& b = p.track->points[k];
                if (!a || !b) continue;
                const double d = std::hypot((*a)[0] - (*b)[0], (*a)[1] - (*b)[1]);
                pxSum += d;
                if (eyes > 0) nmeSum += d / eyes;
                ++r.pointSamples;
            }
        }
        r.series.push_back(s);
    }
    r.compared = static_cast<long>(errors.size());
    if (r.compared == 0)
        return fail("no frame of the track is in TRACK where the truth has the face in view (" +
                    std::to_string(r.inViewFrames) + " in view): nothing to compare");
    {
        const double n = static_cast<double>(r.compared);
        r.mae = {r.mae.yaw / n, r.mae.pitch / n, r.mae.roll / n};
        r.translationMae = tSum / n;
        const size_t tenth = std::max<size_t>(1, errors.size() / 10);
        auto meanOf = [&](size_t from, size_t count) {
            AngleErrors m;
            for (size_t i = from; i < from + count; ++i) {
                m.yaw += errors[i].yaw / static_cast<double>(count);
                m.pitch += errors[i].pitch / static_cast<double>(count);
                m.roll += errors[i].roll / static_cast<double>(count);
            }
            return m;
        };
        r.firstTenth = meanOf(0, tenth);
        r.lastTenth = meanOf(errors.size() - tenth, tenth);
    }
    if (r.pointSamples > 0) {
        r.pointMeanPx = pxSum / static_cast<double>(r.pointSamples);
        r.pointNme = nmeSum / static_cast<double>(r.pointSamples);
    }
    return r;
}

std::string formatReport(const EvalReport& r) {
    char buf[2048];
    const double share = r.inViewFrames > 0 ? static_cast<double>(r.compared) / r.inViewFrames : 0;
    std::snprintf(buf, sizeof buf,
                  "frames_truth %ld\nframes_in_view %ld\nframes_track %ld\nframes_compared %ld\n"
                  "frames_lost %ld\ntrack_share %.4f\n"
                  "yaw_mae_deg %.3f\npitch_mae_deg %.3f\nroll_mae_deg %.3f\nmean_mae_deg %.3f\n"
                  "yaw_max_deg %.3f\npitch_max_deg %.3f\nroll_max_deg %.3f\n"
                  "first_tenth_mae_deg %.3f\nlast_tenth_mae_deg %.3f\n"
                  "tx_mae_mm %.2f\nty_mae_mm %.2f\ntz_mae_mm %.2f\n"
                  "point_samples %ld\npoint_mean_px %.3f\npoint_nme %.4f\n",
                  r.truthFrames, r.inViewFrames, r.trackFrames, r.compared, r.lostFrames, share,
                  r.mae.yaw, r.mae.pitch, r.mae.roll, r.mae.mean(), r.maxError.yaw,
                  r.maxError.pitch, r.maxError.roll, r.firstTenth.mean(), r.lastTenth.mean(),
                  r.translationMae.x(), r.translationMae.y(), r.translationMae.z(), r.pointSamples,
                  r.pointMeanPx, r.pointNme);
    return buf;
}

// --- plot ----------------------------------------------------------------------------

namespace {

struct Rgb {
    uint8_t r, g, b;
};

// A 5x7 bitmap font for the few characters the plot writes (rows top to bottom, bit 4 is
// the leftmost pixel).
const std::map<char, std::array<uint8_t, 7>>& glyphs() {
    static const std::map<char, std::array<uint8_t, 7>> g = {
        {'0', {14, 17, 19, 21, 25, 17, 14}}, {'1', {4, 12, 4, 4, 4, 4, 14}},
        {'2', {14, 17, 1, 2, 4, 8, 31}},     {'3', {31, 2, 4, 2, 1, 17, 14}},
        {'4', {2, 6, 10, 18, 31, 2, 2}},     {'5', {31, 16, 30, 1, 1, 17, 14}},
        {'6', {6, 8, 16, 30, 17, 17, 14}},   {'7', {31, 1, 2, 4, 8, 8, 8}},
        {'8', {14, 17, 17, 14, 17, 17, 14}}, {'9', {14, 17, 17, 15, 1, 2, 12}},
        {'-', {0, 0, 0, 31, 0, 0, 0}},       {'.', {0, 0, 0, 0, 0, 12, 12}},
        {'+', {0, 4, 4, 31, 4, 4, 0}},       {' ', {0, 0, 0, 0, 0, 0, 0}},
        {'a', {0, 0, 14, 1, 15, 17, 15}},    {'c', {0, 0, 14, 16, 16, 17, 14}},
        {'d', {1, 1, 13, 19, 17, 17, 15}},   {'e', {0, 0, 14, 17, 31, 16, 14}},
        {'g', {0, 15, 17, 17, 15, 1, 14}},   {'h', {16, 16, 22, 25, 17, 17, 17}},
        {'i', {4, 0, 12, 4, 4, 4, 14}},      {'k', {16, 16, 18, 20, 24, 20, 18}},
        {'l', {12, 4, 4, 4, 4, 4, 14}},      {'m', {0, 0, 26, 21, 21, 17, 17}},
        {'o', {0, 0, 14, 17, 17, 17, 14}},   {'p', {0, 0, 30, 17, 30, 16, 16}},
        {'r', {0, 0, 22, 25, 16, 16, 16}},   {'s', {0, 0, 14, 16, 14, 1, 30}},
        {'t', {8, 8, 28, 8, 8, 9, 6}},       {'u', {0, 0, 17, 17, 17, 19, 13}},
        {'w', {0, 0, 17, 17, 21, 21, 10}},   {'y', {0, 0, 17, 17, 15, 1, 14}},
        {'L', {16, 16, 16, 16, 16, 16, 31}}, {'O', {14, 17, 17, 17, 17, 17, 14}},
        {'S', {15, 16, 16, 14, 1, 1, 30}},   {'T', {31, 4, 4, 4, 4, 4, 4}},
        {'n', {0, 0, 22, 25, 17, 17, 17}},   {'A', {14, 17, 17, 31, 17, 17, 17}},
        {'R', {30, 17, 17, 30, 20, 18, 17}}, {'C', {14, 17, 16, 16, 16, 17, 14}},
        {'K', {17, 18, 20, 24, 20, 18, 17}},
    };
    return g;
}

class Canvas {
public:
    explicit Canvas(RgbImage& img) : img_(img) {}
    void put(int x, int y, Rgb c) {
        if (x < 0 || y < 0 || x >= img_.width || y >= img_.height) return;
        uint8_t* p = img_.row(y) + 3 * x;
        p[0] = c.r;
        p[1] = c.g;
        p[2] = c.b;
    }
    void hline(int x0, int x1, int y, Rgb c) {
        for (int x = x0; x <= x1; ++x) put(x, y, c);
    }
    void vline(int x, int y0, int y1, Rgb c) {
        for (int y = std::min(y0, y1); y <= std::max(y0, y1); ++y) put(x, y, c);
    }
    // A 2 px wide line (Bresenham).
    void line(int x0, int y0, int x1, int y1, Rgb c) {
        const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
        const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
        int err = dx + dy;
        for (;;) {
            put(x0, y0, c);
            put(x0, y0 + 1, c);
            if (x0 == x1 && y0 == y1) break;
            const int e2 = 2 * err;
            if (e2 >= dy) {
                err += dy;
                x0 += sx;
            }
            if (e2 <= dx) {
                err += dx;
                y0 += sy;
            }
        }
    }
    void text(int x, int y, const std::string& s, Rgb c) {
        for (char ch : s) {
            auto it = glyphs().find(ch);
            if (it != glyphs().end())
                for (int row = 0; row < 7; ++row)
                    for (int col = 0; col < 5; ++col)
                        if (it->second[static_cast<size_t>(row)] & (16 >> col))
                            put(x + col, y + row, c);
            x += 6;
        }
    }

private:
    RgbImage& img_;
};

}  // namespace

RgbImage plotReport(const EvalReport& r, int width, int panelHeight) {
    RgbImage img;
    img.width = width;
    img.height = 3 * panelHeight + 24;
    img.pixels.assign(static_cast<size_t>(img.width) * img.height * 3, 255);
    Canvas c(img);
    const Rgb grid{225, 225, 225}, axis{120, 120, 120}, ink{40, 40, 40};
    const Rgb truthInk{30, 100, 220}, estInk{220, 60, 30}, lostInk{255, 215, 215};
    const int left = 44, right = width - 8;
    const double tMax = r.series.empty() ? 1.0 : std::max(1e-3, r.series.back().tS);

    const char* names[3] = {"yaw deg", "pitch deg", "roll deg"};
    for (int panel = 0; panel < 3; ++panel) {
        const int top = panel * panelHeight + 12, bottom = top + panelHeight - 20;
        auto value = [&](const EulerDeg& e) {
            return panel == 0 ? e.yaw : panel == 1 ? e.pitch : e.roll;
        };
        double lim = 10;
        for (const SeriesPoint& s : r.series) {
            lim = std::max(lim, std::abs(value(s.truth)));
            if (s.tracked) lim = std::max(lim, std::abs(value(s.estimate)));
        }
        lim = std::ceil(lim / 10) * 10;
        auto X = [&](double t) { return left + static_cast<int>((right - left) * t / tMax); };
        auto Y = [&](double v) {
            return top + static_cast<int>((bottom - top) * (lim - v) / (2 * lim));
        };
        // Frames the estimate is not in TRACK, shaded.
        for (size_t i = 0; i < r.series.size(); ++i)
            if (!r.series[i].tracked) {
                const int x0 = X(r.series[i].tS);
                const int x1 = i + 1 < r.series.size() ? X(r.series[i + 1].tS) : x0;
                for (int x = x0; x <= std::max(x0, x1); ++x) c.vline(x, top, bottom, lostInk);
            }
        for (double v = -lim; v <= lim + 1e-9; v += 10) {
            c.hline(left, right, Y(v), v == 0 ? axis : grid);
            char label[16];
            std::snprintf(label, sizeof label, "%+.0f", v);
            if (std::fmod(v, 20) == 0 || lim <= 20) c.text(4, Y(v) - 3, label, ink);
        }
        for (int s = 0; s <= static_cast<int>(tMax); s += tMax > 30 ? 10 : tMax > 10 ? 5 : 1)
            c.vline(X(s), bottom, bottom + 3, axis);
        c.vline(left, top, bottom, axis);
        c.text(left + 6, top + 2, names[panel], ink);
        for (size_t i = 1; i < r.series.size(); ++i) {
            const SeriesPoint &a = r.series[i - 1], &b = r.series[i];
            c.line(X(a.tS), Y(value(a.truth)), X(b.tS), Y(value(b.truth)), truthInk);
            if (a.tracked && b.tracked)
                c.line(X(a.tS), Y(value(a.estimate)), X(b.tS), Y(value(b.estimate)), estInk);
        }
    }
    const int legendY = 3 * panelHeight + 8;
    c.hline(left, left + 20, legendY + 3, truthInk);
    c.text(left + 26, legendY, "truth", ink);
    c.hline(left + 70, left + 90, legendY + 3, estInk);
    c.text(left + 96, legendY, "track", ink);
    for (int x = left + 140; x < left + 160; ++x) c.vline(x, legendY, legendY + 6, lostInk);
    c.text(left + 166, legendY, "not TRACK", ink);
    char span[32];
    std::snprintf(span, sizeof span, "%.1f s", tMax);
    c.text(right - 6 * static_cast<int>(std::strlen(span)), legendY, span, ink);
    return img;
}

}  // namespace am::tool
