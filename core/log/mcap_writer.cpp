#include "core/log/mcap_writer.hpp"

#include <algorithm>
#include <cassert>

#include "core/log/crc32.hpp"
#include "core/log/mcap_bytes.hpp"
#include "core/log/mcap_format.hpp"

namespace fbpf::core::log {

namespace {

using namespace detail;  // NOLINT(google-build-using-namespace): the record encoders

void put_map(std::vector<std::uint8_t>& out,
             const std::vector<std::pair<std::string, std::string>>& map) {
  const std::size_t at = out.size();
  put_u32(out, 0);
  for (const auto& [k, v] : map) {
    put_string(out, k);
    put_string(out, v);
  }
  patch_u32(out, at, static_cast<std::uint32_t>(out.size() - at - 4));
}

void put_schema(std::vector<std::uint8_t>& out, std::uint16_t id, std::string_view name,
                std::string_view encoding, std::string_view data) {
  const std::size_t at = begin_record(out, McapOpcode::kSchema);
  put_u16(out, id);
  put_string(out, name);
  put_string(out, encoding);
  put_string(out, data);  // Bytes: u32 length + bytes, as a String
  end_record(out, at);
}

void put_channel(std::vector<std::uint8_t>& out, std::uint16_t id, std::uint16_t schema_id,
                 std::string_view topic, std::string_view encoding,
                 const std::vector<std::pair<std::string, std::string>>& metadata) {
  const std::size_t at = begin_record(out, McapOpcode::kChannel);
  put_u16(out, id);
  put_u16(out, schema_id);
  put_string(out, topic);
  put_string(out, encoding);
  put_map(out, metadata);
  end_record(out, at);
}

}  // namespace

McapWriter::McapWriter(McapWriterOptions options) : options_(std::move(options)) {
  chunk_.reserve(options_.chunk_reserve_bytes);
  out_.reserve(options_.chunk_reserve_bytes + 4096);
  scratch_.reserve(4096);
  scratch_.insert(scratch_.end(), kMcapMagic.begin(), kMcapMagic.end());
  const std::size_t at = begin_record(scratch_, McapOpcode::kHeader);
  put_string(scratch_, options_.profile);
  put_string(scratch_, options_.library);
  end_record(scratch_, at);
  emit_data(scratch_);
}

void McapWriter::emit_data(std::span<const std::uint8_t> bytes) {
  // The Data End's CRC covers the data section from the file's first byte (the magic).
  data_crc_ = crc32(bytes, data_crc_);
  out_.insert(out_.end(), bytes.begin(), bytes.end());
}

std::uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                     std::string_view data) {
  assert(!finished_);
  schemas_.push_back({std::string(name), std::string(encoding), std::string(data)});
  const auto id = static_cast<std::uint16_t>(schemas_.size());  // 0 is "no schema"
  scratch_.clear();
  put_schema(scratch_, id, name, encoding, data);
  emit_data(scratch_);
  return id;
}

std::uint16_t McapWriter::add_channel(
    std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
    const std::vector<std::pair<std::string, std::string>>& metadata) {
  assert(!finished_);
  const auto id = static_cast<std::uint16_t>(channels_.size());
  Channel c;
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  c.index.reserve(1024);
  channels_.push_back(std::move(c));
  scratch_.clear();
  put_channel(scratch_, id, schema_id, topic, message_encoding, metadata);
  emit_data(scratch_);
  return id;
}

void McapWriter::add_message(std::uint16_t channel_id, std::uint64_t log_time_ns,
                             std::uint64_t publish_time_ns, std::string_view data) {
  add_message(channel_id, log_time_ns, publish_time_ns,
              std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(data.data()),
                                            data.size()));
}

void McapWriter::add_message(std::uint16_t channel_id, std::uint64_t log_time_ns,
                             std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) {
  assert(!finished_ && channel_id < channels_.size());
  Channel& c = channels_[channel_id];
  if (chunk_messages_ == 0) {
    chunk_start_ns_ = log_time_ns;
    chunk_end_ns_ = log_time_ns;
  }
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  if (message_count_ == 0) {
    start_ns_ = log_time_ns;
    end_ns_ = log_time_ns;
  }
  start_ns_ = std::min(start_ns_, log_time_ns);
  end_ns_ = std::max(end_ns_, log_time_ns);
  c.index.emplace_back(log_time_ns, chunk_.size());
  const std::size_t at = begin_record(chunk_, McapOpcode::kMessage);
  put_u16(chunk_, channel_id);
  put_u32(chunk_, c.sequence++);
  put_u64(chunk_, log_time_ns);
  put_u64(chunk_, publish_time_ns);
  put_bytes(chunk_, data);  // the rest of the record, no length of its own
  end_record(chunk_, at);
  ++c.messages;
  ++chunk_messages_;
  ++message_count_;
}

void McapWriter::close_chunk() {
  if (chunk_messages_ == 0) {
    return;
  }
  ChunkIndex index;
  index.start_ns = chunk_start_ns_;
  index.end_ns = chunk_end_ns_;
  index.offset = bytes();
  index.records_bytes = chunk_.size();
  index.message_index_offsets.reserve(channels_.size());
  // Chunk: start, end, uncompressed size, uncompressed CRC, compression, records (u64 length).
  scratch_.clear();
  const std::size_t at = begin_record(scratch_, McapOpcode::kChunk);
  put_u64(scratch_, chunk_start_ns_);
  put_u64(scratch_, chunk_end_ns_);
  put_u64(scratch_, chunk_.size());
  put_u32(scratch_, crc32(chunk_));
  put_string(scratch_, "");  // uncompressed
  put_u64(scratch_, chunk_.size());
  patch_u64(scratch_, at, scratch_.size() - at - 8 + chunk_.size());
  emit_data(scratch_);
  emit_data(chunk_);
  index.length = bytes() - index.offset;
  // One Message Index per channel that has messages in the chunk.
  const std::uint64_t indexes_start = bytes();
  for (std::size_t id = 0; id < channels_.size(); ++id) {
    Channel& c = channels_[id];
    if (c.index.empty()) {
      continue;
    }
    index.message_index_offsets.emplace_back(static_cast<std::uint16_t>(id), bytes());
    scratch_.clear();
    const std::size_t mat = begin_record(scratch_, McapOpcode::kMessageIndex);
    put_u16(scratch_, static_cast<std::uint16_t>(id));
    put_u32(scratch_, static_cast<std::uint32_t>(c.index.size() * 16));
    for (const auto& [t, offset] : c.index) {
      put_u64(scratch_, t);
      put_u64(scratch_, offset);
    }
    end_record(scratch_, mat);
    emit_data(scratch_);
    c.index.clear();
  }
  index.message_index_length = bytes() - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  chunk_.clear();
  chunk_messages_ = 0;
}

void McapWriter::finish() {
  if (finished_) {
    return;
  }
  close_chunk();
  scratch_.clear();
  const std::size_t end_at = begin_record(scratch_, McapOpcode::kDataEnd);
  put_u32(scratch_, data_crc_);
  end_record(scratch_, end_at);
  out_.insert(out_.end(), scratch_.begin(), scratch_.end());

  // The summary: each group of records, and where each group starts.
  std::vector<std::uint8_t> s;
  const std::uint64_t summary_start = bytes();
  struct Group {
    McapOpcode op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](McapOpcode op, auto&& body) {
    const std::uint64_t start = summary_start + s.size();
    body();
    const std::uint64_t length = summary_start + s.size() - start;
    if (length > 0) {
      groups.push_back({op, start, length});
    }
  };
  group(McapOpcode::kSchema, [&] {
    for (std::size_t i = 0; i < schemas_.size(); ++i) {
      put_schema(s, static_cast<std::uint16_t>(i + 1), schemas_[i].name, schemas_[i].encoding,
                 schemas_[i].data);
    }
  });
  group(McapOpcode::kChannel, [&] {
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      const Channel& c = channels_[i];
      put_channel(s, static_cast<std::uint16_t>(i), c.schema_id, c.topic, c.message_encoding,
                  c.metadata);
    }
  });
  group(McapOpcode::kStatistics, [&] {
    const std::size_t at = begin_record(s, McapOpcode::kStatistics);
    put_u64(s, message_count_);
    put_u16(s, static_cast<std::uint16_t>(schemas_.size()));
    put_u32(s, static_cast<std::uint32_t>(channels_.size()));
    put_u32(s, 0);  // attachments
    put_u32(s, 0);  // metadata
    put_u32(s, static_cast<std::uint32_t>(chunk_indexes_.size()));
    put_u64(s, start_ns_);
    put_u64(s, end_ns_);
    const std::size_t map_at = s.size();
    put_u32(s, 0);
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      put_u16(s, static_cast<std::uint16_t>(i));
      put_u64(s, channels_[i].messages);
    }
    patch_u32(s, map_at, static_cast<std::uint32_t>(s.size() - map_at - 4));
    end_record(s, at);
  });
  group(McapOpcode::kChunkIndex, [&] {
    for (const ChunkIndex& c : chunk_indexes_) {
      const std::size_t at = begin_record(s, McapOpcode::kChunkIndex);
      put_u64(s, c.start_ns);
      put_u64(s, c.end_ns);
      put_u64(s, c.offset);
      put_u64(s, c.length);
      put_u32(s, static_cast<std::uint32_t>(c.message_index_offsets.size() * 10));
      for (const auto& [id, offset] : c.message_index_offsets) {
        put_u16(s, id);
        put_u64(s, offset);
      }
      put_u64(s, c.message_index_length);
      put_string(s, "");
      put_u64(s, c.records_bytes);  // compressed size: stored as is
      put_u64(s, c.records_bytes);
      end_record(s, at);
    }
  });
  const std::uint64_t summary_offset_start = summary_start + s.size();
  for (const Group& g : groups) {
    const std::size_t at = begin_record(s, McapOpcode::kSummaryOffset);
    put_u8(s, static_cast<std::uint8_t>(g.op));
    put_u64(s, g.start);
    put_u64(s, g.length);
    end_record(s, at);
  }
  // Footer: summary start, summary offset start, and the CRC of everything from the summary's
  // start through the summary offset start field.
  put_u8(s, static_cast<std::uint8_t>(McapOpcode::kFooter));
  put_u64(s, 8 + 8 + 4);
  put_u64(s, summary_start);
  put_u64(s, summary_offset_start);
  const std::uint32_t crc = crc32(std::span<const std::uint8_t>(s.data(), s.size()));
  put_u32(s, crc);
  s.insert(s.end(), kMcapMagic.begin(), kMcapMagic.end());
  out_.insert(out_.end(), s.begin(), s.end());
  finished_ = true;
}

}  // namespace fbpf::core::log
