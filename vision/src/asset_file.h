// Binary asset container shared by the trained vision assets (skin table, eigenfaces).
//
// Layout, all integers little-endian:
//
//   offset  size  field
//   0       4     magic "AMVA" (avatar-mirror vision asset)
//   4       4     kind, a four-character code naming the payload ("SKHT", "EIGF")
//   8       4     version of that payload's layout
//   12      4     payload size in bytes (at most kMaxAssetPayload)
//   16      n     payload
//   16+n    4     CRC-32 (IEEE 802.3, as zlib computes it) of bytes [0, 16+n)
//
// The reader checks each field and names the first one that is wrong, so a truncated,
// corrupted or mismatched file fails with one clear line instead of being misread.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/result.h"

namespace am::vision {

inline constexpr uint32_t kMaxAssetPayload = 64u << 20;

constexpr uint32_t fourcc(char a, char b, char c, char d) {
    return static_cast<uint32_t>(static_cast<uint8_t>(a)) |
           (static_cast<uint32_t>(static_cast<uint8_t>(b)) << 8) |
           (static_cast<uint32_t>(static_cast<uint8_t>(c)) << 16) |
           (static_cast<uint32_t>(static_cast<uint8_t>(d)) << 24);
}

// The whole file image: header, payload and checksum.
std::vector<uint8_t> packAsset(uint32_t kind, uint32_t version, std::span<const uint8_t> payload);

// Checks a file image and returns its payload. `name` (usually the path) starts every error.
Result<std::vector<uint8_t>> unpackAsset(std::span<const uint8_t> file, uint32_t kind,
                                         uint32_t version, const std::string& name);

Status writeAssetFile(const std::string& path, uint32_t kind, uint32_t version,
                      std::span<const uint8_t> payload);
Result<std::vector<uint8_t>> readAssetFile(const std::string& path, uint32_t kind,
                                           uint32_t version);

// Little-endian serialisation helpers for payloads.
class ByteWriter {
public:
    void u8(uint8_t v) { bytes_.push_back(v); }
    void u16(uint16_t v) { put(&v, 2); }
    void u32(uint32_t v) { put(&v, 4); }
    void i16(int16_t v) { put(&v, 2); }
    void f32(float v) { put(&v, 4); }
    void raw(std::span<const uint8_t> v) { bytes_.insert(bytes_.end(), v.begin(), v.end()); }
    const std::vector<uint8_t>& bytes() const { return bytes_; }

private:
    void put(const void* p, size_t n) {  // the host is little-endian (x86-64, aarch64)
        const auto* b = static_cast<const uint8_t*>(p);
        bytes_.insert(bytes_.end(), b, b + n);
    }
    std::vector<uint8_t> bytes_;
};

// Reads fields in order; once a read runs past the end, ok() stays false and reads give 0.
class ByteReader {
public:
    explicit ByteReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
    // The next sizeof(T) bytes as a T (the host is little-endian, as the files).
    template <class T>
    T read() {
        static_assert(std::is_arithmetic_v<T>, "ByteReader reads numbers");
        T v{};
        get(&v, sizeof v);
        return v;
    }
    bool raw(std::span<uint8_t> out) { return get(out.data(), out.size()); }
    bool ok() const { return ok_; }
    size_t remaining() const { return bytes_.size() - pos_; }

private:
    bool get(void* p, size_t n) {
        if (!ok_ || n > bytes_.size() - pos_) {
            ok_ = false;
            std::memset(p, 0, n);
            return false;
        }
        std::memcpy(p, bytes_.data() + pos_, n);
        pos_ += n;
        return true;
    }
    std::span<const uint8_t> bytes_;
    size_t pos_ = 0;
    bool ok_ = true;
};

}  // namespace am::vision
