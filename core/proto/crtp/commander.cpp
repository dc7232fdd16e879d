#include "core/proto/crtp/commander.hpp"

#include <cmath>

namespace fbpf::core::proto::crtp {

namespace {

constexpr std::uint8_t kCommanderChannel = 0;
constexpr std::uint8_t kGenericChannel = 0;
constexpr std::uint8_t kMetaChannel = 1;
constexpr std::uint8_t kMetaNotifySetpointsStop = 0;
constexpr std::size_t kLegacyPayloadBytes = 14;
// Full-state scale factors: metres → millimetres, rad/s → milli-rad/s.
constexpr double kMilli = 1000.0;

Packet four_floats(SetpointType type, float a, float b, float c, float d) {
  Packet p;
  p.header = make_header(Port::kGenericSetpoint, kGenericChannel);
  PayloadWriter w(p);
  w.u8(static_cast<std::uint8_t>(type));
  w.f32(a);
  w.f32(b);
  w.f32(c);
  w.f32(d);
  return p;
}

// Types 1/2/5 are negated by the firmware, 8/9/10 are not (protocol >= 9).
struct YawTypes {
  SetpointType legacy;
  SetpointType current;
};

// Which of the four floats is the yaw rate: the fourth for velocity_world, else the third.
std::size_t yaw_index(SetpointType type) {
  return type == SetpointType::kVelocityWorld || type == SetpointType::kVelocityWorldLegacy ? 3 : 2;
}

bool legacy_yaw_sign(SetpointType type) {
  return type == SetpointType::kVelocityWorldLegacy || type == SetpointType::kZDistanceLegacy ||
         type == SetpointType::kHoverLegacy;
}

Packet yaw_setpoint(YawTypes types, int protocol_version, std::array<float, 4> v) {
  const SetpointType type = protocol_version >= kProtocolNewYawTypes ? types.current : types.legacy;
  if (legacy_yaw_sign(type)) {
    v[yaw_index(type)] = -v[yaw_index(type)];
  }
  return four_floats(type, v[0], v[1], v[2], v[3]);
}

std::size_t expected_payload(SetpointType type) {
  switch (type) {
    case SetpointType::kStop:
      return 0;
    case SetpointType::kFullState:
      return kFullStatePayloadBytes;
    case SetpointType::kManual:
      return kManualPayloadBytes;
    default:
      return kFourFloatPayloadBytes;
  }
}

bool known_type(std::uint8_t type) {
  switch (static_cast<SetpointType>(type)) {
    case SetpointType::kStop:
    case SetpointType::kVelocityWorldLegacy:
    case SetpointType::kZDistanceLegacy:
    case SetpointType::kHoverLegacy:
    case SetpointType::kFullState:
    case SetpointType::kPosition:
    case SetpointType::kVelocityWorld:
    case SetpointType::kZDistance:
    case SetpointType::kHover:
    case SetpointType::kManual:
      return true;
  }
  return false;
}

}  // namespace

Packet encode_legacy_setpoint(const LegacySetpoint& s) {
  Packet p;
  p.header = make_header(Port::kCommander, kCommanderChannel);
  PayloadWriter w(p);
  w.f32(s.roll_right_down_deg);
  w.f32(-s.pitch_nose_down_deg);
  w.f32(s.yaw_rate_cw_dps);
  w.u16(s.thrust);
  return p;
}

Decoded<LegacySetpoint> decode_legacy_setpoint(const Packet& p) {
  if (!p.is(Port::kCommander, kCommanderChannel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  if (p.size != kLegacyPayloadBytes) {
    return decode_error(p.size < kLegacyPayloadBytes ? DecodeError::kTooShort
                                                     : DecodeError::kOversize);
  }
  PayloadReader r(p.payload());
  LegacySetpoint s;
  s.roll_right_down_deg = r.f32();
  s.pitch_nose_down_deg = -r.f32();
  s.yaw_rate_cw_dps = r.f32();
  s.thrust = r.u16();
  return s;
}

Packet encode_stop_setpoint() {
  Packet p;
  p.header = make_header(Port::kGenericSetpoint, kGenericChannel);
  PayloadWriter w(p);
  w.u8(static_cast<std::uint8_t>(SetpointType::kStop));
  return p;
}

Packet encode_velocity_world(const VelocityWorldSetpoint& s, int protocol_version) {
  return yaw_setpoint({SetpointType::kVelocityWorldLegacy, SetpointType::kVelocityWorld},
                      protocol_version, {s.vx_mps, s.vy_mps, s.vz_mps, s.yaw_rate_ccw_dps});
}

Packet encode_zdistance(const ZDistanceSetpoint& s, int protocol_version) {
  return yaw_setpoint({SetpointType::kZDistanceLegacy, SetpointType::kZDistance}, protocol_version,
                      {s.roll_deg, s.pitch_deg, s.yaw_rate_ccw_dps, s.z_m});
}

Packet encode_hover(const HoverSetpoint& s, int protocol_version) {
  return yaw_setpoint({SetpointType::kHoverLegacy, SetpointType::kHover}, protocol_version,
                      {s.vx_mps, s.vy_mps, s.yaw_rate_ccw_dps, s.z_m});
}

Packet encode_full_state(const FullStateSetpoint& s) {
  Packet p;
  p.header = make_header(Port::kGenericSetpoint, kGenericChannel);
  PayloadWriter w(p);
  w.u8(static_cast<std::uint8_t>(SetpointType::kFullState));
  for (const auto* v : {&s.position_m, &s.velocity_mps, &s.acceleration_mps2}) {
    for (float c : *v) {
      w.i16(saturate_i16(static_cast<double>(c) * kMilli));
    }
  }
  w.u32(compress_quaternion(s.attitude));
  for (float c : s.body_rate_radps) {
    w.i16(saturate_i16(static_cast<double>(c) * kMilli));
  }
  return p;
}

Packet encode_position(const PositionSetpoint& s) {
  return four_floats(SetpointType::kPosition, s.x_m, s.y_m, s.z_m, s.yaw_deg);
}

Packet encode_manual(const ManualSetpoint& s) {
  Packet p;
  p.header = make_header(Port::kGenericSetpoint, kGenericChannel);
  PayloadWriter w(p);
  w.u8(static_cast<std::uint8_t>(SetpointType::kManual));
  w.f32(s.roll_deg);
  w.f32(s.pitch_deg);
  w.f32(s.yaw_rate_ccw_dps);
  w.u16(s.thrust);
  w.u8(s.rate_mode ? 1 : 0);
  return p;
}

Decoded<GenericSetpoint> decode_generic_setpoint(const Packet& p) {
  if (!p.is(Port::kGenericSetpoint, kGenericChannel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  if (p.size == 0) {
    return decode_error(DecodeError::kEmpty);
  }
  if (!known_type(p.data[0])) {
    return decode_error(DecodeError::kWrongType);
  }
  GenericSetpoint out;
  out.type = static_cast<SetpointType>(p.data[0]);
  const std::size_t payload = p.size - std::size_t{1};
  // The position type is the one the firmware does not length-check; we still require it.
  if (payload != expected_payload(out.type)) {
    return decode_error(payload < expected_payload(out.type) ? DecodeError::kTooShort
                                                             : DecodeError::kOversize);
  }
  PayloadReader r(p.payload().subspan(1));
  switch (out.type) {
    case SetpointType::kStop:
      break;
    case SetpointType::kFullState: {
      for (auto* v : {&out.full_state.position_m, &out.full_state.velocity_mps,
                      &out.full_state.acceleration_mps2}) {
        for (float& c : *v) {
          c = static_cast<float>(r.i16() / kMilli);
        }
      }
      out.full_state.attitude = decompress_quaternion(r.u32());
      for (float& c : out.full_state.body_rate_radps) {
        c = static_cast<float>(r.i16() / kMilli);
      }
      break;
    }
    case SetpointType::kManual:
      out.values[0] = r.f32();
      out.values[1] = r.f32();
      out.values[2] = r.f32();
      out.thrust = r.u16();
      out.rate_mode = r.u8() == 1;
      break;
    default:
      for (float& v : out.values) {
        v = r.f32();
      }
      if (legacy_yaw_sign(out.type)) {
        out.values[yaw_index(out.type)] = -out.values[yaw_index(out.type)];
      }
      break;
  }
  return out;
}

Packet encode_notify_setpoints_stop(std::uint32_t remain_valid_ms) {
  Packet p;
  p.header = make_header(Port::kGenericSetpoint, kMetaChannel);
  PayloadWriter w(p);
  w.u8(kMetaNotifySetpointsStop);
  w.u32(remain_valid_ms);
  return p;
}

}  // namespace fbpf::core::proto::crtp
