// The prepared-avatar reader (render/avatar_asset.h) on arbitrary bytes: an asset or one line
// of error, never a crash or a read past the input. Each input is also parsed with its
// header's payload size and checksum made to match, so mutations reach the payload's checks
// instead of stopping at the checksum.
#include <algorithm>
#include <cstdlib>
#include <span>
#include <vector>

#include "core/crc32.h"
#include "fuzz.h"
#include "render/avatar_asset.h"

namespace {

void check(std::span<const uint8_t> bytes) {
    using namespace am::render;
    auto asset = parseAvatarAsset(bytes, "fuzz.bin");
    if (!asset.ok()) {
        if (asset.error().find('\n') != std::string::npos) std::abort();  // errors are one line
        return;
    }
    // Whatever loads must hold together.
    const size_t n = asset->positions.size();
    if (asset->normals.size() != n || asset->uvs.size() != n || asset->regions.size() != n ||
        size_t(asset->weights.rows()) != n)
        std::abort();
    for (const AvatarAssetDraw& d : asset->draws) {
        if (d.material >= asset->materials.size()) std::abort();
        for (uint32_t i : d.indices)
            if (i >= n) std::abort();
    }
    for (int v : asset->features.vertex)
        if (v < 0 || size_t(v) >= n) std::abort();
    // And writes back to the same bytes.
    const std::vector<uint8_t> again = serializeAvatarAsset(*asset);
    if (again.size() != bytes.size() || !std::equal(again.begin(), again.end(), bytes.begin()))
        std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace am::render;
    check(std::span(data, size));
    if (size >= kAvatarAssetHeaderBytes) {
        std::vector<uint8_t> sealed(data, data + size);
        const uint32_t payload = static_cast<uint32_t>(size - kAvatarAssetHeaderBytes);
        const uint32_t crc = am::crc32(std::span(sealed).subspan(kAvatarAssetHeaderBytes));
        for (int i = 0; i < 4; ++i) {
            sealed[8 + size_t(i)] = static_cast<uint8_t>(payload >> (8 * i));
            sealed[12 + size_t(i)] = static_cast<uint8_t>(crc >> (8 * i));
        }
        check(sealed);
    }
    return 0;
}
