#include "core/proto/crtp/service.hpp"

#include <algorithm>

#include "core/proto/crtp/commander.hpp"

namespace fbpf::core::proto::crtp {

namespace {

constexpr std::uint8_t kSupervisorCommandChannel = 1;
constexpr std::uint8_t kPlatformCommandChannel = 0;
constexpr std::uint8_t kPlatformVersionChannel = 1;
constexpr std::uint8_t kLocalizationGenericChannel = 1;
constexpr std::uint8_t kLinkEchoChannel = 0;
constexpr std::uint8_t kLinkSourceChannel = 1;

constexpr std::uint8_t kCmdArm = 0x01;
constexpr std::uint8_t kCmdCrashRecovery = 0x02;
constexpr std::uint8_t kCmdEmergencyStop = 0x03;
constexpr std::uint8_t kCmdEmergencyStopKeepalive = 0x04;
// Deprecated localization types with the same meaning.
constexpr std::uint8_t kLocEmergencyStop = 3;
constexpr std::uint8_t kLocEmergencyStopWatchdog = 4;

constexpr std::uint8_t kSafelinkCommand = 0x05;

Packet command(Port port, std::uint8_t channel, std::span<const std::uint8_t> bytes) {
  Packet p;
  p.header = make_header(port, channel);
  PayloadWriter w(p);
  w.bytes(bytes);
  return p;
}

Packet supervisor_or(int protocol_version, Port old_port, std::uint8_t old_channel,
                     std::span<const std::uint8_t> new_bytes,
                     std::span<const std::uint8_t> old_bytes) {
  if (protocol_version >= kProtocolSupervisorPort) {
    return command(Port::kSupervisor, kSupervisorCommandChannel, new_bytes);
  }
  return command(old_port, old_channel, old_bytes);
}

}  // namespace

Packet encode_arm(bool arm, int protocol_version) {
  const std::uint8_t bytes[] = {kCmdArm, static_cast<std::uint8_t>(arm ? 1 : 0)};
  return supervisor_or(protocol_version, Port::kPlatform, kPlatformCommandChannel, bytes, bytes);
}

Packet encode_crash_recovery(int protocol_version) {
  const std::uint8_t bytes[] = {kCmdCrashRecovery};
  return supervisor_or(protocol_version, Port::kPlatform, kPlatformCommandChannel, bytes, bytes);
}

Packet encode_emergency_stop(int protocol_version) {
  const std::uint8_t now[] = {kCmdEmergencyStop};
  const std::uint8_t old[] = {kLocEmergencyStop};
  return supervisor_or(protocol_version, Port::kLocalization, kLocalizationGenericChannel, now,
                       old);
}

Packet encode_emergency_stop_keepalive(int protocol_version) {
  const std::uint8_t now[] = {kCmdEmergencyStopKeepalive};
  const std::uint8_t old[] = {kLocEmergencyStopWatchdog};
  return supervisor_or(protocol_version, Port::kLocalization, kLocalizationGenericChannel, now,
                       old);
}

Packet encode_version_request(VersionCommand c) {
  const std::uint8_t bytes[] = {static_cast<std::uint8_t>(c)};
  return command(Port::kPlatform, kPlatformVersionChannel, bytes);
}

Packet encode_echo(std::span<const std::uint8_t> payload) {
  return command(Port::kLink, kLinkEchoChannel,
                 payload.first(std::min(payload.size(), kMaxDataBytes)));
}

Packet encode_link_source() {
  return command(Port::kLink, kLinkSourceChannel, {});
}

Packet encode_safelink_enable() {
  Packet p;
  p.header = kNullHeader;
  PayloadWriter w(p);
  w.u8(kSafelinkCommand);
  w.u8(1);
  return p;
}

bool is_safelink_enable(const Packet& p) {
  return p.is_null() && p.size >= 2 && p.data[0] == kSafelinkCommand && p.data[1] == 1;
}

}  // namespace fbpf::core::proto::crtp
