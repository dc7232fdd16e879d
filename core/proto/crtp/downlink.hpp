// What comes back: the Crazyradio's ack transfers (docs/crtp.md §1.3, §1.4) and the CRTP
// replies fbpf reads from them (console text, version replies, arming replies, echoes).
// Everything here reads untrusted bytes: any input gives a value or a DecodeError, never a crash.
// Thread context: any; no allocation.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "core/proto/crtp/packet.hpp"

namespace fbpf::core::proto::crtp {

// The status byte of a bulk IN (PA firmware and Crazyradio 2.0 write it alike).
struct AckStatus {
  bool acked = false;             // bit 0
  bool power_detector = false;    // bit 1: signal above about -64 dBm
  bool invalid_settings = false;  // bit 2, inline mode only: 250K or channel > 100 on a CR2
  std::uint8_t retries = 0;       // bits 4-7: hardware retransmissions of this packet
};
[[nodiscard]] AckStatus decode_ack_status(std::uint8_t status);

// An ack with its payload: a downlink CRTP packet, or nothing (a lone status byte).
struct Ack {
  AckStatus status;
  bool has_packet = false;
  Packet packet;
  std::uint8_t rssi_inverted_dbm = 0;  // inline mode 2 only; 0 otherwise
};

// Largest ack payload the radio carries (ESB): 32 bytes, of which a CRTP packet uses <= 31.
inline constexpr std::size_t kMaxAckPayloadBytes = 32;

// Legacy mode bulk IN: [status][ack payload 0..32]. Empty → kEmpty; more than 33 bytes or a
// payload longer than a CRTP frame → kOversize; a payload without the ack bit → kBadValue.
[[nodiscard]] Decoded<Ack> decode_legacy_ack(std::span<const std::uint8_t> in);

// Inline mode bulk IN (Crazyradio 2.0 >= 5.1): [total length][status]([rssi])[payload].
// The length byte must equal the transfer's length.
[[nodiscard]] Decoded<Ack> decode_inline_ack(std::span<const std::uint8_t> in, bool with_rssi);

// An empty downlink: the nRF51 acks with the bare null header when nothing is queued.
[[nodiscard]] inline bool is_empty_downlink(const Ack& ack) {
  return !ack.has_packet || (ack.packet.is_null() && ack.packet.size == 0);
}

// 0:0 console text (not terminated; up to 30 characters per packet).
[[nodiscard]] Decoded<std::string_view> decode_console(const Packet& p);

// 13:1 [0x00, version]: the firmware writes the version as an int32 (5 bytes in all); a single
// version byte is accepted too.
[[nodiscard]] Decoded<int> decode_protocol_version(const Packet& p);
// 13:1 [0x01, tag...] firmware tag, [0x02, type...] device type ("CF2.1").
[[nodiscard]] Decoded<std::string_view> decode_firmware_version(const Packet& p);
[[nodiscard]] Decoded<std::string_view> decode_device_type(const Packet& p);

// Arming reply: 9:1 [0x81, success, is_armed] (protocol >= 12) or 13:0 [0x01, success, is_armed].
struct ArmReply {
  bool success = false;
  bool armed = false;
};
[[nodiscard]] Decoded<ArmReply> decode_arm_reply(const Packet& p);

// 15:0: the echoed payload.
[[nodiscard]] Decoded<std::span<const std::uint8_t>> decode_echo(const Packet& p);
// 15:1: true when the reply starts "Bitcraze Crazyflie".
[[nodiscard]] bool is_crazyflie_source_reply(const Packet& p);

}  // namespace fbpf::core::proto::crtp
