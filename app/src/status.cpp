#include "app/status.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstring>
#include <ctime>

#include "app/json.h"
#include "core/handles.h"

namespace am::app {

const char* stageKey(int stage) {
    static const char* const keys[kStageCount] = {"track", "draw", "present", "capture_to_track",
                                                  "capture_to_present"};
    return keys[stage];
}

const char* stageLabel(int stage) {
    static const char* const labels[kStageCount] = {"track", "draw", "present", "capture-to-track",
                                                    "capture-to-present"};
    return labels[stage];
}

namespace {

// Appends to a fixed buffer; remembers when it ran out of room.
class Writer {
public:
    Writer(char* buf, size_t size) : buf_(buf), size_(size) {}
    void printf(const char* format, ...) __attribute__((format(printf, 2, 3))) {
        if (full_) return;
        va_list args;
        va_start(args, format);
        const int n = std::vsnprintf(buf_ + len_, size_ - len_, format, args);
        va_end(args);
        if (n < 0 || static_cast<size_t>(n) >= size_ - len_)
            full_ = true;
        else
            len_ += static_cast<size_t>(n);
    }
    // A JSON string literal.
    void string(const char* s) {
        printf("\"");
        for (; *s && !full_; ++s) {
            const unsigned char c = static_cast<unsigned char>(*s);
            if (c == '"' || c == '\\')
                printf("\\%c", c);
            else if (c < 0x20)
                printf("\\u%04x", c);
            else
                printf("%c", c);
        }
        printf("\"");
    }
    // A finite number (JSON has no NaN or infinity).
    void number(double v, int decimals) { printf("%.*f", decimals, std::isfinite(v) ? v : 0.0); }
    size_t length() const { return full_ ? 0 : len_; }

private:
    char* buf_;
    size_t size_;
    size_t len_ = 0;
    bool full_ = false;
};

}  // namespace

size_t formatStatusJson(const StatusReport& r, char* buf, size_t size) {
    Writer w(buf, size);
    w.printf("{\n  \"version\": ");
    w.string(r.version);
    w.printf(",\n  \"pid\": %ld,\n  \"written_unix_ms\": %lld,\n  \"uptime_s\": ", r.pid,
             static_cast<long long>(r.writtenUnixMs));
    w.number(r.uptimeS, 1);
    w.printf(",\n  \"state\": ");
    w.string(r.state);
    w.printf(",\n  \"visitors_today\": %ld,\n  \"visitors_total\": %ld,\n", r.visitorsToday,
             r.visitorsTotal);
    w.printf("  \"fps\": {\"in\": ");
    w.number(r.fpsIn, 1);
    w.printf(", \"processed\": ");
    w.number(r.fpsProcessed, 1);
    w.printf(", \"out\": ");
    w.number(r.fpsOut, 1);
    w.printf("},\n  \"latency_window_s\": %d,\n  \"latency_ms\": {\n", r.windowS);
    for (int s = 0; s < kStageCount; ++s) {
        const Percentiles& p = r.latency[s];
        w.printf("    \"%s\": {\"samples\": %ld, ", stageKey(s), p.samples);
        if (p.samples > 0) {
            w.printf("\"p50\": ");
            w.number(p.p50Ms, 3);
            w.printf(", \"p95\": ");
            w.number(p.p95Ms, 3);
            w.printf(", \"p99\": ");
            w.number(p.p99Ms, 3);
        } else {
            w.printf("\"p50\": null, \"p95\": null, \"p99\": null");
        }
        w.printf("}%s\n", s + 1 < kStageCount ? "," : "");
    }
    w.printf(
        "  },\n  \"frames\": {\"captured\": %ld, \"processed\": %ld, \"rendered\": %ld, "
        "\"dropped\": %ld, \"corrupt\": %ld},\n",
        r.captured, r.processed, r.rendered, r.dropped, r.corrupt);
    w.printf("  \"camera\": {\"uri\": ");
    w.string(r.cameraUri);
    w.printf(", \"restarts\": %ld, \"stalls\": %ld, \"reconnects\": %ld},\n", r.cameraRestarts,
             r.cameraStalls, r.cameraReconnects);
    w.printf("  \"config\": {\"path\": ");
    w.string(r.configPath);
    w.printf(", \"reloads\": %ld, \"reload_failures\": %ld}\n}\n", r.reloads, r.reloadFailures);
    return w.length();
}

Status StatusFile::write(const char* data, size_t size) const {
    UniqueFd fd(::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (!fd.isValid()) return fail("status " + tmp_ + ": cannot write: " + errnoText(errno));
    // Readable by a technician's account whatever the service's UMask.
    ::fchmod(fd.get(), 0644);
    size_t done = 0;
    while (done < size) {
        const ssize_t n = ::write(fd.get(), data + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int err = errno;
            fd.reset();
            ::unlink(tmp_.c_str());
            return fail("status " + tmp_ + ": cannot write: " + errnoText(err));
        }
        done += static_cast<size_t>(n);
    }
    if (fd.close() != 0) {
        const int err = errno;
        ::unlink(tmp_.c_str());
        return fail("status " + tmp_ + ": cannot write: " + errnoText(err));
    }
    if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
        const int err = errno;
        ::unlink(tmp_.c_str());
        return fail("status " + path_ + ": cannot replace: " + errnoText(err));
    }
    return {};
}

namespace {

double num(const JsonValue& root, const char* path) {
    const JsonValue* v = root.find(path);
    return v && v->isNumber() ? v->number : 0;
}
std::string str(const JsonValue& root, const char* path) {
    const JsonValue* v = root.find(path);
    return v && v->isString() ? v->string : "?";
}

std::string duration(double s) {
    const long t = static_cast<long>(s);
    char buf[64];
    if (t >= 86400)
        std::snprintf(buf, sizeof buf, "%ldd %02ldh %02ldm", t / 86400, t / 3600 % 24, t / 60 % 60);
    else if (t >= 3600)
        std::snprintf(buf, sizeof buf, "%ldh %02ldm %02lds", t / 3600, t / 60 % 60, t % 60);
    else
        std::snprintf(buf, sizeof buf, "%ldm %02lds", t / 60, t % 60);
    return buf;
}

}  // namespace

int printStatus(const std::string& path, std::FILE* out, std::string& error, double staleS) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) {
        error = "status " + path + ": cannot open: " + std::strerror(errno) +
                (errno == ENOENT ? " (is avatar-mirror running?)" : "");
        return 1;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        error = "status " + path + ": not a regular file";
        return 1;
    }
    // The mirror writes a few KiB; anything much larger is not its file.
    constexpr size_t kMax = 64 * 1024;
    std::string text;
    char buf[4096];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0 && text.size() <= kMax;)
        text.append(buf, static_cast<size_t>(n));
    ::close(fd);
    if (text.size() > kMax) {
        error = "status " + path + ": larger than 64 KiB, not a status file";
        return 1;
    }
    auto parsed = parseJson(text);
    if (!parsed || parsed->type != JsonValue::Type::Object || !parsed->find("version")) {
        error = "status " + path +
                ": not a status file: " + (parsed ? std::string("no \"version\"") : parsed.error());
        return 1;
    }
    const JsonValue& j = *parsed;
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    const double ageS =
        (static_cast<double>(now.tv_sec) * 1000.0 + now.tv_nsec / 1e6 - num(j, "written_unix_ms")) /
        1000.0;

    std::fprintf(out, "avatar-mirror %s, pid %.0f, up %s (status written %.1f s ago)\n",
                 str(j, "version").c_str(), num(j, "pid"), duration(num(j, "uptime_s")).c_str(),
                 ageS < 0 ? 0.0 : ageS);
    std::fprintf(out, "state        %s\n", str(j, "state").c_str());
    std::fprintf(out, "visitors     %.0f today (%.0f since start)\n", num(j, "visitors_today"),
                 num(j, "visitors_total"));
    std::fprintf(out, "fps          in %.1f, processed %.1f, out %.1f\n", num(j, "fps.in"),
                 num(j, "fps.processed"), num(j, "fps.out"));
    std::fprintf(out, "latency ms   p50 / p95 / p99 over the last %.0f s (samples)\n",
                 num(j, "latency_window_s"));
    const JsonValue* latency = j.find("latency_ms");
    if (latency)
        for (const auto& [name, stage] : latency->object) {
            const double samples = num(stage, "samples");
            if (samples <= 0) {
                std::fprintf(out, "  %-20s %8s %8s %8s   (0)\n", name.c_str(), "-", "-", "-");
                continue;
            }
            std::fprintf(out, "  %-20s %8.2f %8.2f %8.2f   (%.0f)\n", name.c_str(),
                         num(stage, "p50"), num(stage, "p95"), num(stage, "p99"), samples);
        }
    std::fprintf(out,
                 "frames       captured %.0f, processed %.0f, rendered %.0f, dropped %.0f, "
                 "corrupt %.0f\n",
                 num(j, "frames.captured"), num(j, "frames.processed"), num(j, "frames.rendered"),
                 num(j, "frames.dropped"), num(j, "frames.corrupt"));
    std::fprintf(out, "camera       %s: restarts %.0f (stalls %.0f, reconnects %.0f)\n",
                 str(j, "camera.uri").c_str(), num(j, "camera.restarts"), num(j, "camera.stalls"),
                 num(j, "camera.reconnects"));
    const std::string config = str(j, "config.path");
    std::fprintf(out, "config       %s: reloads %.0f, failed %.0f\n",
                 config.empty() ? "(built-in defaults)" : config.c_str(), num(j, "config.reloads"),
                 num(j, "config.reload_failures"));
    if (std::fflush(out) != 0 || std::ferror(out)) {
        error = std::string("status: cannot write the output: ") + std::strerror(errno);
        return 1;
    }
    if (ageS > staleS) {
        error = "status " + path + ": written " + std::to_string(static_cast<long>(ageS)) +
                " s ago: avatar-mirror is not running or not responding";
        return 1;
    }
    return 0;
}

}  // namespace am::app
