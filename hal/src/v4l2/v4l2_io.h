// The seam under the V4L2 backend: every system call the camera makes on its device goes
// through a V4l2Io, so that format negotiation, buffer cycling and error paths run on the
// host against recorded device answers (tests/hal/test_v4l2*.cpp). The real one is a thin
// forwarder to the kernel; there is no "testing" flag anywhere in the backend.
//
// Every call returns the kernel's answer as a value: >= 0 on success, -errno on failure.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <utility>

namespace am::hal {

class V4l2Io {
public:
    virtual ~V4l2Io() = default;
    virtual int open(const char* path, int flags) = 0;  // fd or -errno
    virtual void close(int fd) = 0;
    virtual int ioctl(int fd, unsigned long request, void* arg) = 0;  // 0 or -errno (EINTR retried)
    // The mapping, or nullptr with *error = errno.
    virtual void* mmap(int fd, size_t length, off_t offset, int* error) = 0;
    virtual void munmap(void* address, size_t length) = 0;
    // poll(2) for one fd: > 0 with *revents set, 0 on timeout, -errno.
    virtual int poll(int fd, short events, int timeoutMs, short* revents) = 0;
};

// The kernel. One shared instance; stateless, so any thread may use it.
V4l2Io& systemV4l2Io();

// An fd opened through a V4l2Io, closed through it: move-only, as libcamera's UniqueFD.
class V4l2Fd {
public:
    V4l2Fd() = default;
    V4l2Fd(V4l2Io* io, int fd) : io_(io), fd_(fd) {}
    V4l2Fd(V4l2Fd&& other) noexcept : io_(other.io_), fd_(std::exchange(other.fd_, -1)) {}
    V4l2Fd& operator=(V4l2Fd&& other) noexcept {
        if (this != &other) {
            reset();
            io_ = other.io_;
            fd_ = std::exchange(other.fd_, -1);
        }
        return *this;
    }
    V4l2Fd(const V4l2Fd&) = delete;
    V4l2Fd& operator=(const V4l2Fd&) = delete;
    ~V4l2Fd() { reset(); }

    void reset() {
        if (fd_ >= 0) io_->close(fd_);
        fd_ = -1;
    }
    int get() const { return fd_; }
    bool isValid() const { return fd_ >= 0; }

private:
    V4l2Io* io_ = nullptr;
    int fd_ = -1;
};

}  // namespace am::hal
