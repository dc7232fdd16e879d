// McapWriter: builds an MCAP file (https://mcap.dev/spec) in memory, record by record, for a
// caller that writes the bytes out (docs/flight-log.md §2). Messages go into chunks, stored
// uncompressed (compression "", which the specification allows); the caller closes a chunk when
// it likes (the daemon: at least once a second), and a closed chunk's bytes are complete records
// a reader can use even if nothing follows them. Schema and Channel records are written outside
// the chunks as soon as they are added, so every chunk that uses them comes after them.
// finish() writes Data End, the summary (schemas, channels, statistics, chunk indexes), the
// summary offsets, the footer and the closing magic, each CRC filled in.
//
// Allocation: after warm-up (the chunk buffer and each channel's index grown to their largest)
// add_message() does not allocate; close_chunk() appends one chunk index.
//
// Thread context: thread-bound (one writer thread); no I/O, no clock.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace fbpf::core::log {

struct McapWriterOptions {
  std::string profile;  // the Header's profile ("" for none)
  std::string library;  // the Header's library: who wrote the file
  // Reserved for the open chunk (bytes); it grows beyond when a chunk holds more.
  std::size_t chunk_reserve_bytes = 256 * 1024;
};

class McapWriter {
 public:
  // Writes the magic and the Header into pending().
  explicit McapWriter(McapWriterOptions options);

  // Adds a Schema (ids from 1); its record goes out at once.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  // Adds a Channel (ids from 0) on `schema_id` (0: none); its record goes out at once.
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::vector<std::pair<std::string, std::string>>& metadata = {});

  // Appends a Message to the open chunk (opening one). `channel_id` must come from add_channel;
  // times are nanoseconds (the flight log: CLOCK_MONOTONIC). The sequence counts per channel.
  void add_message(std::uint16_t channel_id, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, std::span<const std::uint8_t> data);
  void add_message(std::uint16_t channel_id, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, std::string_view data);

  // Writes the open chunk and its Message Index records into pending(); nothing when none is
  // open.
  void close_chunk();
  // Closes the chunk and ends the file. Nothing may be added afterwards.
  void finish();

  // The bytes produced since the last clear_pending(), in file order.
  [[nodiscard]] std::span<const std::uint8_t> pending() const { return out_; }
  void clear_pending() {
    offset_ += out_.size();
    out_.clear();
  }

  [[nodiscard]] bool chunk_open() const { return chunk_messages_ > 0; }
  [[nodiscard]] std::size_t chunk_bytes() const { return chunk_.size(); }
  [[nodiscard]] std::uint64_t message_count() const { return message_count_; }
  [[nodiscard]] std::uint64_t chunk_count() const { return chunk_indexes_.size(); }
  // Every byte produced so far (the file's size once pending() is written).
  [[nodiscard]] std::uint64_t bytes() const { return offset_ + out_.size(); }
  [[nodiscard]] bool finished() const { return finished_; }

 private:
  struct Channel {
    std::uint16_t schema_id = 0;
    std::string topic;
    std::string message_encoding;
    std::vector<std::pair<std::string, std::string>> metadata;
    std::uint32_t sequence = 0;
    std::uint64_t messages = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> index;  // (log time, offset in chunk)
  };
  struct Schema {
    std::string name, encoding, data;
  };
  struct ChunkIndex {
    std::uint64_t start_ns = 0, end_ns = 0, offset = 0, length = 0;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
    std::uint64_t message_index_length = 0;
    std::uint64_t records_bytes = 0;
  };

  void emit_data(std::span<const std::uint8_t> bytes);

  McapWriterOptions options_;
  std::vector<std::uint8_t> out_;
  std::vector<std::uint8_t> chunk_;
  std::vector<std::uint8_t> scratch_;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::uint64_t offset_ = 0;  // bytes already taken out of out_
  std::uint32_t data_crc_ = 0;
  std::uint64_t chunk_messages_ = 0;
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  std::uint64_t message_count_ = 0;
  std::uint64_t start_ns_ = 0, end_ns_ = 0;
  bool finished_ = false;
};

}  // namespace fbpf::core::log
