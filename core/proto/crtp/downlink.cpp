#include "core/proto/crtp/downlink.hpp"

#include <cstring>

namespace fbpf::core::proto::crtp {

namespace {

constexpr std::uint8_t kAckBit = 0x01;
constexpr std::uint8_t kPowerDetectorBit = 0x02;
constexpr std::uint8_t kInvalidSettingsBit = 0x04;
constexpr unsigned kRetriesShift = 4;

constexpr std::uint8_t kPlatformCommandChannel = 0;
constexpr std::uint8_t kPlatformVersionChannel = 1;
constexpr std::uint8_t kSupervisorCommandChannel = 1;
constexpr std::uint8_t kArmCommand = 0x01;
constexpr std::uint8_t kSupervisorReplyBit = 0x80;
constexpr std::string_view kSourceBanner = "Bitcraze Crazyflie";

Decoded<Ack> ack_from(std::uint8_t status_byte, std::span<const std::uint8_t> payload) {
  Ack ack;
  ack.status = decode_ack_status(status_byte);
  if (payload.empty()) {
    return ack;
  }
  if (!ack.status.acked) {
    return decode_error(DecodeError::kBadValue);
  }
  auto packet = packet_from_frame(payload);
  if (!packet) {
    return decode_error(packet.error());
  }
  ack.has_packet = true;
  ack.packet = *packet;
  return ack;
}

std::string_view text_of(std::span<const std::uint8_t> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

Decoded<std::string_view> version_string(const Packet& p, std::uint8_t command) {
  if (auto ok = expect_typed(p, Port::kPlatform, kPlatformVersionChannel, command); !ok) {
    return decode_error(ok.error());
  }
  std::string_view text = text_of(p.payload().subspan(1));
  // The firmware may pad with zeros.
  if (const auto end = text.find('\0'); end != std::string_view::npos) {
    text = text.substr(0, end);
  }
  return text;
}

}  // namespace

AckStatus decode_ack_status(std::uint8_t status) {
  AckStatus s;
  s.acked = (status & kAckBit) != 0;
  s.power_detector = (status & kPowerDetectorBit) != 0;
  s.invalid_settings = (status & kInvalidSettingsBit) != 0;
  s.retries = static_cast<std::uint8_t>(status >> kRetriesShift);
  return s;
}

Decoded<Ack> decode_legacy_ack(std::span<const std::uint8_t> in) {
  if (in.empty()) {
    return decode_error(DecodeError::kEmpty);
  }
  if (in.size() > 1 + kMaxAckPayloadBytes) {
    return decode_error(DecodeError::kOversize);
  }
  auto ack = ack_from(in[0], in.subspan(1));
  if (ack) {
    ack->status.invalid_settings = false;  // reserved in legacy mode
  }
  return ack;
}

Decoded<Ack> decode_inline_ack(std::span<const std::uint8_t> in, bool with_rssi) {
  const std::size_t header = with_rssi ? 3 : 2;
  if (in.empty()) {
    return decode_error(DecodeError::kEmpty);
  }
  if (in.size() < header) {
    return decode_error(DecodeError::kTooShort);
  }
  if (in.size() > header + kMaxAckPayloadBytes) {
    return decode_error(DecodeError::kOversize);
  }
  if (in[0] != in.size()) {
    return decode_error(DecodeError::kBadValue);
  }
  auto ack = ack_from(in[1], in.subspan(header));
  if (ack && with_rssi) {
    ack->rssi_inverted_dbm = in[2];
  }
  return ack;
}

Decoded<std::string_view> decode_console(const Packet& p) {
  if (!p.is(Port::kConsole, 0)) {
    return decode_error(DecodeError::kWrongPort);
  }
  return text_of(p.payload());
}

Decoded<int> decode_protocol_version(const Packet& p) {
  if (auto ok = expect_typed(p, Port::kPlatform, kPlatformVersionChannel, 0x00); !ok) {
    return decode_error(ok.error());
  }
  PayloadReader r(p.payload().subspan(1));
  if (p.size == 2) {
    return static_cast<int>(r.u8());
  }
  if (p.size != 5) {
    return decode_error(p.size < 5 ? DecodeError::kTooShort : DecodeError::kOversize);
  }
  const std::int32_t version = r.i32();
  if (version < 0) {
    return decode_error(DecodeError::kBadValue);
  }
  return static_cast<int>(version);
}

Decoded<std::string_view> decode_firmware_version(const Packet& p) {
  return version_string(p, 0x01);
}

Decoded<std::string_view> decode_device_type(const Packet& p) {
  return version_string(p, 0x02);
}

Decoded<ArmReply> decode_arm_reply(const Packet& p) {
  std::uint8_t expected = 0;
  if (p.is(Port::kSupervisor, kSupervisorCommandChannel)) {
    expected = kArmCommand | kSupervisorReplyBit;
  } else if (p.is(Port::kPlatform, kPlatformCommandChannel)) {
    expected = kArmCommand;
  } else {
    return decode_error(DecodeError::kWrongPort);
  }
  if (p.size == 0) {
    return decode_error(DecodeError::kEmpty);
  }
  if (p.data[0] != expected) {
    return decode_error(DecodeError::kWrongType);
  }
  if (p.size < 3) {
    return decode_error(DecodeError::kTooShort);
  }
  return ArmReply{p.data[1] != 0, p.data[2] != 0};
}

Decoded<std::span<const std::uint8_t>> decode_echo(const Packet& p) {
  if (!p.is(Port::kLink, 0)) {
    return decode_error(DecodeError::kWrongPort);
  }
  return p.payload();
}

bool is_crazyflie_source_reply(const Packet& p) {
  return p.is(Port::kLink, 1) && p.size >= kSourceBanner.size() &&
         std::memcmp(p.data.data(), kSourceBanner.data(), kSourceBanner.size()) == 0;
}

}  // namespace fbpf::core::proto::crtp
