// The table of contents (TOC) that the log port (5) and the param port (2) share, version 2
// commands on channel 0 (docs/crtp.md §8.1; firmware log.c, param_logic.c; Bitcraze docs
// crtp_log, crtp_parameters):
//   info  [0x03]          → [0x03, count u16, crc u32] (+ log: max blocks u8, max ops u8)
//   item  [0x02, id u16]  → [0x02, id u16, type u8, group\0, name\0]; an id past the end gets
//                           the lone byte [0x02]
// The CRC identifies the TOC: a host that has a TOC with that CRC cached needs no download.
// Thread context: any. The packet codecs do not allocate; Toc (the downloaded table) does.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/proto/crtp/packet.hpp"

namespace fbpf::core::proto::crtp {

inline constexpr std::uint8_t kTocChannel = 0;
inline constexpr std::uint8_t kTocCmdItemV2 = 0x02;
inline constexpr std::uint8_t kTocCmdInfoV2 = 0x03;

struct TocInfo {
  std::uint16_t count = 0;
  std::uint32_t crc = 0;
  // Log port only (0 on the param port): the firmware's LOG_MAX_BLOCKS and LOG_MAX_OPS.
  std::uint8_t max_blocks = 0;
  std::uint8_t max_ops = 0;
};

// One TOC entry as it comes off the wire: group and name view the packet's bytes.
struct TocItemView {
  std::uint16_t id = 0;
  std::uint8_t type = 0;  // the port's raw type byte (log.hpp, param.hpp read it)
  std::string_view group;
  std::string_view name;
};

// `port` is Port::kLog or Port::kParam.
[[nodiscard]] Packet encode_toc_info_request(Port port);
[[nodiscard]] Packet encode_toc_item_request(Port port, std::uint16_t id);

// kWrongPort, kWrongType; kTooShort below 7 bytes (log: 9).
[[nodiscard]] Decoded<TocInfo> decode_toc_info(const Packet& p, Port port);
// kTooShort for a truncated item (the lone [0x02] too: see is_toc_item_past_end), kBadValue
// when group or name is not terminated, empty (name) or not printable.
[[nodiscard]] Decoded<TocItemView> decode_toc_item(const Packet& p, Port port);
// The firmware's answer to an id past the end: [0x02] alone.
[[nodiscard]] bool is_toc_item_past_end(const Packet& p, Port port);

// The Crazyflie's side (the simulated Crazyflie): the same layouts. An item whose group and
// name do not fit one packet (the firmware asserts at build time) gives kOversize.
[[nodiscard]] Packet encode_toc_info_reply(Port port, const TocInfo& info);
[[nodiscard]] Decoded<Packet> encode_toc_item_reply(Port port, const TocItemView& item);
[[nodiscard]] Packet encode_toc_item_past_end(Port port);

// A NUL-terminated group or variable name at bytes[offset..] (printable ASCII, no space):
// advances `offset` past the NUL, or nothing (offset unchanged) without one.
[[nodiscard]] std::optional<std::string_view> read_toc_name(std::span<const std::uint8_t> bytes,
                                                            std::size_t& offset);
// Writes `name` and its NUL (the caller checked that it fits).
void write_toc_name(PayloadWriter& w, std::string_view name);

// A downloaded TOC: entries by id (entries[i].id == i), looked up by "group.name".
struct TocEntry {
  std::uint16_t id = 0;
  std::uint8_t type = 0;
  std::string group;
  std::string name;
  [[nodiscard]] std::string full_name() const { return group + "." + name; }
};

class Toc {
 public:
  Toc() = default;
  Toc(std::uint32_t crc, std::vector<TocEntry> entries);

  [[nodiscard]] std::uint32_t crc() const { return crc_; }
  [[nodiscard]] std::span<const TocEntry> entries() const { return entries_; }
  [[nodiscard]] std::size_t size() const { return entries_.size(); }
  // "group.name" → its entry, or nullptr.
  [[nodiscard]] const TocEntry* find(std::string_view full_name) const;
  [[nodiscard]] const TocEntry* find(std::string_view group, std::string_view name) const;

 private:
  std::uint32_t crc_ = 0;
  std::vector<TocEntry> entries_;
};

}  // namespace fbpf::core::proto::crtp
