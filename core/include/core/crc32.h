// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, as zlib's crc32() computes it): the
// checksum of the project's binary assets (the vision assets and the prepared avatars).
#pragma once

#include <cstdint>
#include <span>

namespace am {

// The CRC of `bytes`, continuing from `previous` (0 to start).
uint32_t crc32(std::span<const uint8_t> bytes, uint32_t previous = 0);

}  // namespace am
