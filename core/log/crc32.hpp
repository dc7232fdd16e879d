// CRC-32 as MCAP uses it (docs/flight-log.md §2): the IEEE 802.3 / zlib polynomial, reflected
// (0xEDB88320), initial value and final XOR 0xFFFFFFFF.
// Thread context: reentrant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace fbpf::core::log {

// Continues a CRC over `bytes`: crc32(b, crc32(a)) == crc32(a ++ b); crc32({}) == 0.
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace fbpf::core::log
