// `avatar-mirror --status` on an arbitrary file: one line of error or a printed status
// (exit 0 or 1), never a crash; the JSON reader's errors are one line that says where.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "app/json.h"
#include "app/status.h"
#include "fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    const auto parsed = am::app::parseJson(text);
    if (!parsed && (parsed.error().rfind("json: offset ", 0) != 0 ||
                    parsed.error().find('\n') != std::string::npos))
        std::abort();

    // One scratch file for the whole run, removed when the program exits normally (a crash
    // leaves it, next to the crashing input).
    struct ScratchFile {
        std::string path;
        ScratchFile() {
            const char* dir = std::getenv("TMPDIR");
            std::string name = std::string(dir && *dir ? dir : "/tmp") + "/am_fuzz_status_XXXXXX";
            const int fd = ::mkstemp(name.data());
            if (fd < 0) std::abort();
            ::close(fd);
            path = name;
        }
        ~ScratchFile() { ::unlink(path.c_str()); }
    };
    static const ScratchFile scratch;
    const std::string& path = scratch.path;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(text.data(), 1, text.size(), f) != text.size() || std::fclose(f) != 0)
        std::abort();
    std::FILE* out = std::fopen("/dev/null", "w");
    if (!out) std::abort();
    std::string error;
    // Any age is fresh enough: the fuzzer's files carry arbitrary times.
    const int code = am::app::printStatus(path, out, error, 1e300);
    std::fclose(out);
    if (code != 0 && code != 1) std::abort();
    if (code == 1 && (error.empty() || error.find('\n') != std::string::npos)) std::abort();
    return 0;
}
