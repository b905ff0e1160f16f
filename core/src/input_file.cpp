#include "core/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

namespace am {
namespace {

const char* kindOf(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a plain file";
}

Status regularOrFail(const std::string& path, const struct stat& st) {
    if (S_ISREG(st.st_mode)) return {};
    return fail(path + ": not a regular file (" + kindOf(st.st_mode) + ")");
}

}  // namespace

Status checkRegularFile(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        return fail(path + ": cannot open: " + std::strerror(errno));
    return regularOrFail(path, st);
}

Result<std::string> readRegularFile(const std::string& path, size_t maxBytes) {
    // Checked before opening (opening a FIFO for reading waits for a writer) and again on
    // the descriptor, in case the name was replaced in between.
    if (auto s = checkRegularFile(path); !s) return Error{s.error()};
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) return fail(path + ": cannot open: " + std::strerror(errno));
    struct stat st {};
    Status status = ::fstat(fd, &st) == 0
                        ? regularOrFail(path, st)
                        : Status(fail(path + ": cannot open: " + std::strerror(errno)));
    // A file already larger than the bound is refused without reading it; the bound is
    // still kept while reading, as the file may grow.
    if (status && static_cast<uint64_t>(st.st_size) > maxBytes)
        status = fail(path + ": larger than " + formatBytes(maxBytes));
    std::string text;
    if (status) {
        char buf[16384];
        for (;;) {
            const ssize_t n = ::read(fd, buf, sizeof buf);
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) {
                status = fail(path + ": read error: " + std::strerror(errno));
                break;
            }
            if (n == 0) break;
            if (text.size() + static_cast<size_t>(n) > maxBytes) {
                status = fail(path + ": larger than " + formatBytes(maxBytes));
                break;
            }
            text.append(buf, static_cast<size_t>(n));
        }
    }
    ::close(fd);
    if (!status) return Error{status.error()};
    return text;
}

std::string formatBytes(size_t bytes) {
    if (bytes >= (1u << 20) && bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
    if (bytes >= (1u << 10) && bytes % (1u << 10) == 0) return std::to_string(bytes >> 10) + " KiB";
    return std::to_string(bytes) + " bytes";
}

}  // namespace am
