#include "asset_file.h"

#include <array>
#include <cerrno>
#include <cstdio>
#include <memory>

#include "core/crc32.h"

namespace am::vision {
namespace {

constexpr uint32_t kMagic = fourcc('A', 'M', 'V', 'A');
constexpr size_t kHeaderSize = 16;

std::string fourccText(uint32_t v) {
    std::string s;
    for (int i = 0; i < 4; ++i) {
        const char c = static_cast<char>((v >> (8 * i)) & 0xFF);
        s += (c >= 32 && c < 127) ? c : '?';
    }
    return s;
}

uint32_t readU32(const uint8_t* p) {
    return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
           (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
void writeU32(std::vector<uint8_t>& out, uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

struct FileCloser {
    void operator()(FILE* f) const { std::fclose(f); }
};

}  // namespace

std::vector<uint8_t> packAsset(uint32_t kind, uint32_t version, std::span<const uint8_t> payload) {
    std::vector<uint8_t> out;
    out.reserve(kHeaderSize + payload.size() + 4);
    writeU32(out, kMagic);
    writeU32(out, kind);
    writeU32(out, version);
    writeU32(out, static_cast<uint32_t>(payload.size()));
    out.insert(out.end(), payload.begin(), payload.end());
    writeU32(out, crc32(out));
    return out;
}

Result<std::vector<uint8_t>> unpackAsset(std::span<const uint8_t> file, uint32_t kind,
                                         uint32_t version, const std::string& name) {
    if (file.size() < kHeaderSize + 4)
        return fail(name + ": truncated: " + std::to_string(file.size()) +
                    " bytes, shorter than an asset header");
    const uint32_t magic = readU32(file.data());
    if (magic != kMagic)
        return fail(name + ": not an avatar-mirror asset (magic '" + fourccText(magic) +
                    "', expected 'AMVA')");
    const uint32_t fileKind = readU32(file.data() + 4);
    if (fileKind != kind)
        return fail(name + ": wrong asset kind '" + fourccText(fileKind) + "', expected '" +
                    fourccText(kind) + "'");
    const uint32_t fileVersion = readU32(file.data() + 8);
    if (fileVersion != version)
        return fail(name + ": unsupported version " + std::to_string(fileVersion) + " of '" +
                    fourccText(kind) + "', this build reads version " + std::to_string(version));
    const uint32_t size = readU32(file.data() + 12);
    if (size > kMaxAssetPayload)
        return fail(name + ": corrupt header: payload size " + std::to_string(size) +
                    " is implausible");
    if (file.size() != kHeaderSize + static_cast<size_t>(size) + 4)
        return fail(name + ": truncated or padded: " + std::to_string(file.size()) +
                    " bytes, header says " + std::to_string(kHeaderSize + size + 4));
    const uint32_t stored = readU32(file.data() + kHeaderSize + size);
    const uint32_t actual = crc32(file.first(kHeaderSize + size));
    if (stored != actual) return fail(name + ": checksum mismatch (file is corrupt)");
    return std::vector<uint8_t>(file.begin() + kHeaderSize, file.begin() + kHeaderSize + size);
}

Status writeAssetFile(const std::string& path, uint32_t kind, uint32_t version,
                      std::span<const uint8_t> payload) {
    const std::vector<uint8_t> bytes = packAsset(kind, version, payload);
    std::unique_ptr<FILE, FileCloser> f(std::fopen(path.c_str(), "wb"));
    if (!f) return fail(path + ": cannot create: " + std::strerror(errno));
    if (std::fwrite(bytes.data(), 1, bytes.size(), f.get()) != bytes.size())
        return fail(path + ": write failed: " + std::strerror(errno));
    if (std::fclose(f.release()) != 0)
        return fail(path + ": write failed: " + std::strerror(errno));
    return {};
}

Result<std::vector<uint8_t>> readAssetFile(const std::string& path, uint32_t kind,
                                           uint32_t version) {
    std::unique_ptr<FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
    if (!f) return fail(path + ": cannot open: " + std::strerror(errno));
    std::vector<uint8_t> bytes;
    std::array<uint8_t, 65536> chunk{};
    size_t n = 0;
    while ((n = std::fread(chunk.data(), 1, chunk.size(), f.get())) > 0) {
        bytes.insert(bytes.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
        if (bytes.size() > kMaxAssetPayload + 64) return fail(path + ": too large to be an asset");
    }
    if (std::ferror(f.get())) return fail(path + ": read failed: " + std::strerror(errno));
    return unpackAsset(bytes, kind, version, path);
}

}  // namespace am::vision
