// Little-endian field encoding for MCAP records (https://mcap.dev/spec: "all numbers are
// little-endian"; String = u32 length + UTF-8; Bytes = u32 length + bytes). Internal to
// core/log. Thread context: reentrant.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/log/mcap_format.hpp"

namespace fbpf::core::log::detail {

inline void put_u8(std::vector<std::uint8_t>& out, std::uint8_t v) {
  out.push_back(v);
}

template <class U>
void put_le(std::vector<std::uint8_t>& out, U v) {
  for (std::size_t i = 0; i < sizeof(U); ++i) {
    out.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
  }
}
inline void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  put_le(out, v);
}
inline void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  put_le(out, v);
}
inline void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  put_le(out, v);
}

inline void put_bytes(std::vector<std::uint8_t>& out, std::span<const std::uint8_t> b) {
  out.insert(out.end(), b.begin(), b.end());
}
inline void put_string(std::vector<std::uint8_t>& out, std::string_view s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}

// Overwrites 8 bytes at `at` (a record's length, filled in once the content is written).
inline void patch_u64(std::vector<std::uint8_t>& out, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) {
    out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
}
inline void patch_u32(std::vector<std::uint8_t>& out, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) {
    out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
}

// Starts a record: opcode and a length to patch; returns where the length is.
inline std::size_t begin_record(std::vector<std::uint8_t>& out, McapOpcode op) {
  put_u8(out, static_cast<std::uint8_t>(op));
  const std::size_t at = out.size();
  put_u64(out, 0);
  return at;
}
inline void end_record(std::vector<std::uint8_t>& out, std::size_t length_at) {
  patch_u64(out, length_at, out.size() - length_at - 8);
}

}  // namespace fbpf::core::log::detail
