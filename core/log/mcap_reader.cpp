#include "core/log/mcap_reader.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <string_view>

#include "core/log/crc32.hpp"
#include "core/log/mcap_format.hpp"

namespace fbpf::core::log {

namespace {

// Reads little-endian fields from one record's content; every read is bounds-checked and a
// failed one leaves `ok` false (the caller reports the record's offset).
class Cursor {
 public:
  explicit Cursor(std::span<const std::uint8_t> bytes) : b_(bytes) {}

  template <class U>
  U le() {
    if (!need(sizeof(U))) {
      return 0;
    }
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(U); ++i) {
      v |= static_cast<std::uint64_t>(b_[at_ + i]) << (8 * i);
    }
    at_ += sizeof(U);
    return static_cast<U>(v);
  }
  std::uint8_t u8() { return le<std::uint8_t>(); }
  std::uint16_t u16() { return le<std::uint16_t>(); }
  std::uint32_t u32() { return le<std::uint32_t>(); }
  std::uint64_t u64() { return le<std::uint64_t>(); }

  std::span<const std::uint8_t> take(std::uint64_t n) {
    if (!need(n)) {
      return {};
    }
    auto s = b_.subspan(at_, static_cast<std::size_t>(n));
    at_ += static_cast<std::size_t>(n);
    return s;
  }
  std::string string() {
    const std::uint32_t n = u32();
    const auto s = take(n);
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }
  std::vector<std::pair<std::string, std::string>> string_map() {
    std::vector<std::pair<std::string, std::string>> map;
    const std::uint32_t n = u32();
    Cursor inner(take(n));
    while (ok_ && inner.ok_ && inner.remaining() > 0) {
      std::string k = inner.string();
      std::string v = inner.string();
      map.emplace_back(std::move(k), std::move(v));
    }
    ok_ = ok_ && inner.ok_;
    return map;
  }
  std::span<const std::uint8_t> rest() { return take(remaining()); }
  [[nodiscard]] std::size_t remaining() const { return b_.size() - at_; }
  [[nodiscard]] bool ok() const { return ok_; }

 private:
  bool need(std::uint64_t n) {
    if (!ok_ || n > remaining()) {
      ok_ = false;
      return false;
    }
    return true;
  }
  std::span<const std::uint8_t> b_;
  std::size_t at_ = 0;
  bool ok_ = true;
};

std::string at_offset(std::uint64_t offset) {
  return "at byte " + std::to_string(offset);
}

const char* opcode_name(std::uint8_t op) {
  switch (static_cast<McapOpcode>(op)) {
    case McapOpcode::kHeader:
      return "Header";
    case McapOpcode::kFooter:
      return "Footer";
    case McapOpcode::kSchema:
      return "Schema";
    case McapOpcode::kChannel:
      return "Channel";
    case McapOpcode::kMessage:
      return "Message";
    case McapOpcode::kChunk:
      return "Chunk";
    case McapOpcode::kMessageIndex:
      return "Message Index";
    case McapOpcode::kDataEnd:
      return "Data End";
    default:
      return "record";
  }
}

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : b_(bytes) {}

  Expected<McapFile> run() {
    if (b_.size() < kMcapMagic.size() ||
        !std::equal(kMcapMagic.begin(), kMcapMagic.end(), b_.begin())) {
      return make_error("not an MCAP file: it does not start with the MCAP magic");
    }
    std::uint64_t at = kMcapMagic.size();
    bool header = false;
    bool data_end = false;
    std::optional<std::uint64_t> summary_start;
    while (true) {
      if (at == b_.size()) {
        note_end(at, data_end ? "after the summary without a footer" : "without Data End");
        return std::move(file_);
      }
      if (b_.size() - at < kRecordPrefixBytes) {
        note_end(at, "inside a record's header");
        return std::move(file_);
      }
      const std::uint8_t op = b_[at];
      Cursor prefix(b_.subspan(static_cast<std::size_t>(at) + 1, 8));
      const std::uint64_t length = prefix.u64();
      const std::uint64_t content_at = at + kRecordPrefixBytes;
      if (length > b_.size() - content_at) {
        note_end(at, std::string("inside a ") + opcode_name(op) + " record of " +
                         std::to_string(length) + " bytes");
        return std::move(file_);
      }
      const auto content =
          b_.subspan(static_cast<std::size_t>(content_at), static_cast<std::size_t>(length));
      const std::uint64_t next = content_at + length;
      const auto where = at_offset(at);
      if (!header) {
        if (op != static_cast<std::uint8_t>(McapOpcode::kHeader)) {
          return make_error(std::string("the first record is a ") + opcode_name(op) + " (" + where +
                            "), not the Header");
        }
        Cursor c(content);
        file_.profile = c.string();
        file_.library = c.string();
        if (!c.ok()) {
          return make_error("the Header " + where + " is malformed");
        }
        header = true;
        file_.data_bytes = next;
        at = next;
        continue;
      }
      if (op == static_cast<std::uint8_t>(McapOpcode::kFooter)) {
        Cursor c(content);
        const std::uint64_t s_start = c.u64();
        const std::uint64_t s_offset_start = c.u64();
        const std::uint32_t crc = c.u32();
        if (!c.ok()) {
          return make_error("the Footer " + where + " is malformed");
        }
        (void)s_offset_start;
        if (s_start != 0 && crc != 0) {
          if (s_start > at) {
            return make_error("the Footer " + where + " points its summary past itself");
          }
          const auto covered = b_.subspan(static_cast<std::size_t>(s_start),
                                          static_cast<std::size_t>(content_at + 16 - s_start));
          if (crc32(covered) != crc) {
            return make_error("the summary's CRC does not match (Footer " + where + ")");
          }
        }
        if (b_.size() - next < kMcapMagic.size()) {
          note_end(next, "inside the closing magic");
          return std::move(file_);
        }
        if (!std::equal(kMcapMagic.begin(), kMcapMagic.end(),
                        b_.begin() + static_cast<std::ptrdiff_t>(next))) {
          return make_error("the closing magic after the Footer " + where + " is wrong");
        }
        file_.complete = data_end;
        if (!data_end) {
          file_.end_note = "the file has a Footer but no Data End";
        }
        return std::move(file_);
      }
      if (data_end) {
        // The summary and summary offset sections: copies of what the data section held.
        if (!summary_start) {
          summary_start = at;
        }
        at = next;
        continue;
      }
      switch (static_cast<McapOpcode>(op)) {
        case McapOpcode::kSchema:
        case McapOpcode::kChannel:
        case McapOpcode::kMessage:
          if (auto ok = record(op, content, at); !ok) {
            return Unexpected(ok.error());
          }
          break;
        case McapOpcode::kChunk:
          if (auto ok = chunk(content, at); !ok) {
            return Unexpected(ok.error());
          }
          break;
        case McapOpcode::kDataEnd: {
          Cursor c(content);
          const std::uint32_t crc = c.u32();
          if (!c.ok()) {
            return make_error("the Data End " + where + " is malformed");
          }
          if (crc != 0 && crc32(b_.first(static_cast<std::size_t>(at))) != crc) {
            return make_error("the data section's CRC does not match (Data End " + where + ")");
          }
          data_end = true;
          break;
        }
        case McapOpcode::kHeader:
          return make_error("a second Header " + where);
        default:
          break;  // Message Index, Attachment, Metadata, unknown: not needed to read messages
      }
      if (!data_end) {
        file_.data_bytes = next;
      }
      at = next;
    }
  }

 private:
  void note_end(std::uint64_t at, const std::string& where) {
    file_.complete = false;
    file_.end_note = "the file ends " + where + " " + at_offset(at) + " (of " +
                     std::to_string(b_.size()) + "): cut short";
  }

  Expected<void> record(std::uint8_t op, std::span<const std::uint8_t> content, std::uint64_t at) {
    Cursor c(content);
    const auto where = at_offset(at);
    switch (static_cast<McapOpcode>(op)) {
      case McapOpcode::kSchema: {
        McapSchema s;
        s.id = c.u16();
        s.name = c.string();
        s.encoding = c.string();
        s.data = c.string();
        if (!c.ok()) {
          return make_error("the Schema " + where + " is malformed (a length runs past it)");
        }
        if (s.id == 0) {
          return make_error("the Schema " + where + " has id 0, which MCAP reserves");
        }
        for (const McapSchema& o : file_.schemas) {
          if (o.id == s.id) {
            if (o.name != s.name || o.encoding != s.encoding || o.data != s.data) {
              return make_error("the Schema " + where + " redefines schema " +
                                std::to_string(s.id));
            }
            return {};
          }
        }
        file_.schemas.push_back(std::move(s));
        return {};
      }
      case McapOpcode::kChannel: {
        McapChannel ch;
        ch.id = c.u16();
        ch.schema_id = c.u16();
        ch.topic = c.string();
        ch.message_encoding = c.string();
        ch.metadata = c.string_map();
        if (!c.ok()) {
          return make_error("the Channel " + where + " is malformed (a length runs past it)");
        }
        if (ch.schema_id != 0 &&
            std::none_of(file_.schemas.begin(), file_.schemas.end(),
                         [&](const McapSchema& s) { return s.id == ch.schema_id; })) {
          return make_error("the Channel " + where + " (\"" + ch.topic + "\") names schema " +
                            std::to_string(ch.schema_id) + ", which no Schema before it defines");
        }
        if (const McapChannel* o = file_.channel(ch.id)) {
          if (o->topic != ch.topic || o->schema_id != ch.schema_id ||
              o->message_encoding != ch.message_encoding) {
            return make_error("the Channel " + where + " redefines channel " +
                              std::to_string(ch.id));
          }
          return {};
        }
        file_.channels.push_back(std::move(ch));
        return {};
      }
      case McapOpcode::kMessage: {
        McapMessage m;
        m.channel_id = c.u16();
        m.sequence = c.u32();
        m.log_time_ns = c.u64();
        m.publish_time_ns = c.u64();
        const auto data = c.rest();
        if (!c.ok()) {
          return make_error("the Message " + where + " is shorter than its fields");
        }
        if (file_.channel(m.channel_id) == nullptr) {
          return make_error("the Message " + where + " is on channel " +
                            std::to_string(m.channel_id) + ", which no Channel before it defines");
        }
        m.data.assign(reinterpret_cast<const char*>(data.data()), data.size());
        file_.messages.push_back(std::move(m));
        return {};
      }
      default:
        return {};
    }
  }

  Expected<void> chunk(std::span<const std::uint8_t> content, std::uint64_t at) {
    Cursor c(content);
    const auto where = at_offset(at);
    (void)c.u64();  // message start time
    (void)c.u64();  // message end time
    const std::uint64_t uncompressed_size = c.u64();
    const std::uint32_t crc = c.u32();
    const std::string compression = c.string();
    const std::uint64_t records_length = c.u64();
    const auto records = c.take(records_length);
    if (!c.ok()) {
      return make_error("the Chunk " + where + " is malformed (a length runs past it)");
    }
    if (!compression.empty()) {
      return make_error("the Chunk " + where + " is compressed (\"" + compression +
                        "\"); this reader reads uncompressed chunks only");
    }
    if (uncompressed_size != records.size()) {
      return make_error("the Chunk " + where + " says " + std::to_string(uncompressed_size) +
                        " bytes of records but holds " + std::to_string(records.size()));
    }
    if (crc != 0 && crc32(records) != crc) {
      return make_error("the Chunk " + where + " does not match its CRC (its records are damaged)");
    }
    // The records inside: complete ones only (a chunk is written whole).
    const std::uint64_t base = at + kRecordPrefixBytes + (content.size() - records.size());
    std::uint64_t i = 0;
    while (i < records.size()) {
      if (records.size() - i < kRecordPrefixBytes) {
        return make_error("the Chunk " + where + " ends inside a record");
      }
      const std::uint8_t op = records[static_cast<std::size_t>(i)];
      Cursor prefix(records.subspan(static_cast<std::size_t>(i) + 1, 8));
      const std::uint64_t length = prefix.u64();
      if (length > records.size() - i - kRecordPrefixBytes) {
        return make_error("the Chunk " + where + " holds a record (" + at_offset(base + i) +
                          ") longer than the chunk");
      }
      const auto inner = records.subspan(static_cast<std::size_t>(i + kRecordPrefixBytes),
                                         static_cast<std::size_t>(length));
      if (op == static_cast<std::uint8_t>(McapOpcode::kSchema) ||
          op == static_cast<std::uint8_t>(McapOpcode::kChannel) ||
          op == static_cast<std::uint8_t>(McapOpcode::kMessage)) {
        if (auto ok = record(op, inner, base + i); !ok) {
          return ok;
        }
      }
      i += kRecordPrefixBytes + length;
    }
    ++file_.chunks;
    return {};
  }

  std::span<const std::uint8_t> b_;
  McapFile file_;
};

}  // namespace

const McapChannel* McapFile::channel(std::uint16_t id) const {
  for (const McapChannel& c : channels) {
    if (c.id == id) {
      return &c;
    }
  }
  return nullptr;
}

Expected<McapFile> read_mcap(std::span<const std::uint8_t> bytes) {
  return Reader(bytes).run();
}

}  // namespace fbpf::core::log
