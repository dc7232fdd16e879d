#include "core/proto/crtp/toc.hpp"

#include <algorithm>

namespace fbpf::core::proto::crtp {

namespace {

constexpr std::size_t kParamInfoBytes = 7;  // cmd, count u16, crc u32
constexpr std::size_t kLogInfoBytes = 9;    // ... max blocks u8, max ops u8
constexpr std::size_t kItemFixedBytes = 4;  // cmd, id u16, type u8

Packet toc_packet(Port port) {
  Packet p;
  p.header = make_header(port, kTocChannel);
  return p;
}

}  // namespace

Packet encode_toc_info_request(Port port) {
  Packet p = toc_packet(port);
  PayloadWriter(p).u8(kTocCmdInfoV2);
  return p;
}

Packet encode_toc_item_request(Port port, std::uint16_t id) {
  Packet p = toc_packet(port);
  PayloadWriter w(p);
  w.u8(kTocCmdItemV2);
  w.u16(id);
  return p;
}

Decoded<TocInfo> decode_toc_info(const Packet& p, Port port) {
  if (auto ok = expect_typed(p, port, kTocChannel, kTocCmdInfoV2); !ok) {
    return decode_error(ok.error());
  }
  const bool log = port == Port::kLog;
  if (p.size < (log ? kLogInfoBytes : kParamInfoBytes)) {
    return decode_error(DecodeError::kTooShort);
  }
  PayloadReader r(p.payload().subspan(1));
  TocInfo info;
  info.count = r.u16();
  info.crc = r.u32();
  if (log) {
    info.max_blocks = r.u8();
    info.max_ops = r.u8();
  }
  return info;
}

Decoded<TocItemView> decode_toc_item(const Packet& p, Port port) {
  if (auto ok = expect_typed(p, port, kTocChannel, kTocCmdItemV2); !ok) {
    return decode_error(ok.error());
  }
  // Group and name take at least 1 and 2 bytes (an empty group still has its NUL).
  if (p.size < kItemFixedBytes + 3) {
    return decode_error(DecodeError::kTooShort);
  }
  PayloadReader r(p.payload().subspan(1));
  TocItemView item;
  item.id = r.u16();
  item.type = r.u8();
  std::size_t offset = kItemFixedBytes;
  const auto group = read_toc_name(p.payload(), offset);
  const auto name = group ? read_toc_name(p.payload(), offset) : std::nullopt;
  if (!group || !name || name->empty()) {
    return decode_error(DecodeError::kBadValue);
  }
  item.group = *group;
  item.name = *name;
  return item;
}

bool is_toc_item_past_end(const Packet& p, Port port) {
  return p.is(port, kTocChannel) && p.size == 1 && p.data[0] == kTocCmdItemV2;
}

Packet encode_toc_info_reply(Port port, const TocInfo& info) {
  Packet p = toc_packet(port);
  PayloadWriter w(p);
  w.u8(kTocCmdInfoV2);
  w.u16(info.count);
  w.u32(info.crc);
  if (port == Port::kLog) {
    w.u8(info.max_blocks);
    w.u8(info.max_ops);
  }
  return p;
}

Decoded<Packet> encode_toc_item_reply(Port port, const TocItemView& item) {
  if (kItemFixedBytes + item.group.size() + 1 + item.name.size() + 1 > kMaxDataBytes) {
    return decode_error(DecodeError::kOversize);
  }
  Packet p = toc_packet(port);
  PayloadWriter w(p);
  w.u8(kTocCmdItemV2);
  w.u16(item.id);
  w.u8(item.type);
  write_toc_name(w, item.group);
  write_toc_name(w, item.name);
  return p;
}

Packet encode_toc_item_past_end(Port port) {
  Packet p = toc_packet(port);
  PayloadWriter(p).u8(kTocCmdItemV2);
  return p;
}

std::optional<std::string_view> read_toc_name(std::span<const std::uint8_t> bytes,
                                              std::size_t& offset) {
  if (offset >= bytes.size()) {
    return std::nullopt;
  }
  const auto begin = bytes.begin() + static_cast<std::ptrdiff_t>(offset);
  const auto nul = std::find(begin, bytes.end(), std::uint8_t{0});
  if (nul == bytes.end() ||
      !std::all_of(begin, nul, [](std::uint8_t c) { return c > 0x20 && c < 0x7F; })) {
    return std::nullopt;
  }
  const std::string_view s(reinterpret_cast<const char*>(bytes.data() + offset),
                           static_cast<std::size_t>(nul - begin));
  offset += s.size() + 1;
  return s;
}

void write_toc_name(PayloadWriter& w, std::string_view name) {
  w.bytes({reinterpret_cast<const std::uint8_t*>(name.data()), name.size()});
  w.u8(0);
}

Toc::Toc(std::uint32_t crc, std::vector<TocEntry> entries)
    : crc_(crc), entries_(std::move(entries)) {}

const TocEntry* Toc::find(std::string_view full_name) const {
  const auto dot = full_name.find('.');
  if (dot == std::string_view::npos) {
    return nullptr;
  }
  return find(full_name.substr(0, dot), full_name.substr(dot + 1));
}

const TocEntry* Toc::find(std::string_view group, std::string_view name) const {
  const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const TocEntry& e) {
    return e.group == group && e.name == name;
  });
  return it == entries_.end() ? nullptr : &*it;
}

}  // namespace fbpf::core::proto::crtp
