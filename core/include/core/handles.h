// Move-only owners of the handles the hardware and file code holds: a file descriptor, a
// memory mapping, a stdio stream. Each releases its handle when destroyed or reset, so
// an early return cannot leak one. Header-only: the runtime-loaded camera modules, which
// link no copy of am_core, use them too.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <utility>

namespace am {

// A file descriptor; -1 when empty.
class UniqueFd {
public:
    UniqueFd() = default;
    explicit UniqueFd(int fd) : fd_(fd) {}
    UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
    UniqueFd& operator=(UniqueFd&& other) noexcept {
        reset(other.release());
        return *this;
    }
    ~UniqueFd() { reset(); }

    int get() const { return fd_; }
    bool isValid() const { return fd_ >= 0; }
    // Gives the descriptor up without closing it.
    int release() { return std::exchange(fd_, -1); }
    // Closes the held descriptor (if any) and holds `fd`.
    void reset(int fd = -1) {
        if (fd_ >= 0) ::close(fd_);
        fd_ = fd;
    }
    // Closes now and says how: 0, or -1 with errno set (a write-back error of the file).
    int close() { return fd_ >= 0 ? ::close(release()) : 0; }

private:
    int fd_ = -1;
};

// A mapping made by mmap(); empty (isValid() false) when mmap() failed, errno then says why.
class Mapping {
public:
    Mapping() = default;
    Mapping(size_t length, int prot, int flags, int fd, off_t offset = 0)
        : address_(::mmap(nullptr, length, prot, flags, fd, offset)), length_(length) {
        if (address_ == MAP_FAILED) {
            address_ = nullptr;
            length_ = 0;
        }
    }
    Mapping(Mapping&& other) noexcept
        : address_(std::exchange(other.address_, nullptr)),
          length_(std::exchange(other.length_, 0)) {}
    Mapping& operator=(Mapping&& other) noexcept {
        if (this != &other) {
            reset();
            address_ = std::exchange(other.address_, nullptr);
            length_ = std::exchange(other.length_, 0);
        }
        return *this;
    }
    ~Mapping() { reset(); }

    bool isValid() const { return address_ != nullptr; }
    uint8_t* data() const { return static_cast<uint8_t*>(address_); }
    size_t size() const { return length_; }
    void reset() {
        if (address_) ::munmap(address_, length_);
        address_ = nullptr;
        length_ = 0;
    }

private:
    void* address_ = nullptr;
    size_t length_ = 0;
};

// A stdio stream from fopen(); empty when fopen() failed, errno then says why.
class UniqueFile {
public:
    UniqueFile() = default;
    UniqueFile(const char* path, const char* mode) : file_(std::fopen(path, mode)) {}
    UniqueFile(UniqueFile&& other) noexcept : file_(std::exchange(other.file_, nullptr)) {}
    UniqueFile& operator=(UniqueFile&& other) noexcept {
        if (this != &other) {
            (void)close();
            file_ = std::exchange(other.file_, nullptr);
        }
        return *this;
    }
    ~UniqueFile() { (void)close(); }

    std::FILE* get() const { return file_; }
    bool isValid() const { return file_ != nullptr; }
    // Flushes and closes now: 0, or EOF with errno set when buffered data could not be
    // written. Empty afterwards either way.
    int close() { return file_ ? std::fclose(std::exchange(file_, nullptr)) : 0; }

private:
    std::FILE* file_ = nullptr;
};

}  // namespace am
