// read_mcap: reads an MCAP file (https://mcap.dev/spec) from its bytes by scanning its records
// from the start, so that a file cut short (no Data End, summary or footer: the writer was
// killed) still reads up to its last complete record (docs/flight-log.md §2). The summary is not
// needed and only checked (its CRC); chunks must be uncompressed (what McapWriter writes).
//
// Errors (bad magic, a length that does not fit its record, a CRC mismatch, a message on a
// channel never defined, a compressed chunk) name the byte offset of the record. A file that
// simply ends early is not an error: `complete` is false and `end_note` says where it ends.
//
// Thread context: reentrant (a pure function of the bytes).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/common/expected.hpp"

namespace fbpf::core::log {

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::vector<std::pair<std::string, std::string>> metadata;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::string data;
};

struct McapFile {
  std::string profile, library;
  std::vector<McapSchema> schemas;    // in file order
  std::vector<McapChannel> channels;  // in file order
  std::vector<McapMessage> messages;  // in file order
  std::uint64_t chunks = 0;           // complete chunks read
  // Data End, the summary, the footer and the closing magic are all there.
  bool complete = false;
  // Where the records stop when the file ends early (empty when complete).
  std::string end_note;
  // The bytes up to the end of the last complete data record.
  std::uint64_t data_bytes = 0;

  // The channel of `id`, or nullptr.
  [[nodiscard]] const McapChannel* channel(std::uint16_t id) const;
};

[[nodiscard]] Expected<McapFile> read_mcap(std::span<const std::uint8_t> bytes);

}  // namespace fbpf::core::log
