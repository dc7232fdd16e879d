// Arming, emergency stop, version queries and link services (docs/crtp.md §2, §3.5).
// The arming and emergency-stop encoders pick the port by protocol version: the supervisor port
// (9:1) from protocol 12, before that the platform port (13:0) for arming and the deprecated
// localization types (6:1 types 3/4) for emergency stop and its watchdog.
// Thread context: any; no allocation.
#pragma once

#include <cstdint>
#include <span>

#include "core/proto/crtp/packet.hpp"

namespace fbpf::core::proto::crtp {

// Protocol >= 12: 9:1 [0x01, arm]; older: 13:0 [0x01, arm]. Reply: see decode_arm_reply().
[[nodiscard]] Packet encode_arm(bool arm, int protocol_version);
// Protocol >= 12: 9:1 [0x02]; older: 13:0 [0x02].
[[nodiscard]] Packet encode_crash_recovery(int protocol_version);
// Latched until reboot, no reply. Protocol >= 12: 9:1 [0x03]; older: 6:1 [0x03].
[[nodiscard]] Packet encode_emergency_stop(int protocol_version);
// After the first one the firmware stops the motors unless another comes within 1 s.
// Protocol >= 12: 9:1 [0x04]; older: 6:1 [0x04].
[[nodiscard]] Packet encode_emergency_stop_keepalive(int protocol_version);

// Platform 13:1 version commands: [0x00] protocol version, [0x01] firmware tag string,
// [0x02] device type string.
enum class VersionCommand : std::uint8_t {
  kProtocol = 0x00,
  kFirmware = 0x01,
  kDeviceType = 0x02,
};
[[nodiscard]] Packet encode_version_request(VersionCommand command);

// Link 15:0 echo: the Crazyflie sends the packet back unchanged. Payload beyond 30 bytes is cut.
[[nodiscard]] Packet encode_echo(std::span<const std::uint8_t> payload);
// Link 15:1 source: the reply is 30 bytes starting "Bitcraze Crazyflie" (cflib's probe before
// it asks for the protocol version).
[[nodiscard]] Packet encode_link_source();

// The nRF51 link-layer null packet FF 05 01 that turns safelink on; its ack echoes it.
[[nodiscard]] Packet encode_safelink_enable();
[[nodiscard]] bool is_safelink_enable(const Packet& p);

}  // namespace fbpf::core::proto::crtp
