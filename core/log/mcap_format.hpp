// The MCAP container's constants (the MCAP format specification, https://mcap.dev/spec, major
// version 0): the magic, the record opcodes, the encodings the flight log uses. Every record is
// <opcode u8><content length u64><content>, little-endian; strings and byte arrays carry a u32
// length, a chunk's records a u64 one (docs/flight-log.md §2).
// Thread context: constants only.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace fbpf::core::log {

// 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n': at the start and at the end of a file.
inline constexpr std::array<std::uint8_t, 8> kMcapMagic = {0x89, 'M', 'C',  'A',
                                                           'P',  '0', '\r', '\n'};

enum class McapOpcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// <opcode u8><length u64>
inline constexpr std::size_t kRecordPrefixBytes = 9;

// The well-known encodings (https://mcap.dev/spec/registry) Foxglove reads without a plugin.
inline constexpr std::string_view kJsonMessageEncoding = "json";
inline constexpr std::string_view kJsonSchemaEncoding = "jsonschema";

}  // namespace fbpf::core::log
