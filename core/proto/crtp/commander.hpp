// Setpoints (docs/crtp.md §3.1-3.3): the legacy roll/pitch/yaw-rate/thrust packet on port 3,
// the generic setpoints on port 7 channel 0 and the notify-setpoints-stop meta command on port 7
// channel 1. Every generic payload has the exact length its firmware decoder asserts: a wrong
// length resets the Crazyflie in flight.
//
// Signs. Generic setpoints take yaw rates positive counter-clockwise seen from above (the
// firmware's z-up frame): for protocol >= 9 they go out as-is in the new types 8/9/10, for older
// firmware negated in the legacy types 1/2/5 (which the firmware negates again). The legacy RPYT
// packet keeps cflib's conventions: pitch positive nose down (sent negated, the firmware's
// legacy frame has pitch inverted) and yaw rate positive clockwise (the firmware negates it).
// Thread context: any; no allocation.
#pragma once

#include <array>
#include <cstdint>

#include "core/proto/crtp/packet.hpp"
#include "core/proto/crtp/quaternion.hpp"

namespace fbpf::core::proto::crtp {

// Protocol versions that change what the host must send (platform version query, §2).
inline constexpr int kProtocolNewYawTypes = 9;      // types 8/9/10 with the correct yaw sign
inline constexpr int kProtocolManualSetpoint = 10;  // type 11
inline constexpr int kProtocolSupervisorPort = 12;  // port 9 arming and emergency stop

// Port 3 channel 0, 14 data bytes: f32 roll, f32 pitch, f32 yaw rate, u16 thrust.
struct LegacySetpoint {
  float roll_right_down_deg = 0.0F;  // positive: right side down
  float pitch_nose_down_deg = 0.0F;  // positive: nose down, flies forward (sent negated)
  float yaw_rate_cw_dps = 0.0F;      // positive: clockwise seen from above
  // Raw thrust. The firmware keeps the motors locked until a packet with 0 arrives after boot,
  // zeroes values below 1000 and caps at 60000.
  std::uint16_t thrust = 0;
};
[[nodiscard]] Packet encode_legacy_setpoint(const LegacySetpoint& s);
// The inverse of encode_legacy_setpoint (for tests, fakes and the simulator).
[[nodiscard]] Decoded<LegacySetpoint> decode_legacy_setpoint(const Packet& p);

// Generic setpoint type ids (firmware crtp_commander_generic.c).
enum class SetpointType : std::uint8_t {
  kStop = 0,
  kVelocityWorldLegacy = 1,
  kZDistanceLegacy = 2,
  kHoverLegacy = 5,
  kFullState = 6,
  kPosition = 7,
  kVelocityWorld = 8,
  kZDistance = 9,
  kHover = 10,
  kManual = 11,
};

// Payload bytes after the type byte, as the firmware checks them.
inline constexpr std::size_t kFourFloatPayloadBytes = 16;
inline constexpr std::size_t kFullStatePayloadBytes = 28;
inline constexpr std::size_t kPositionPayloadBytes = 16;
inline constexpr std::size_t kManualPayloadBytes = 15;

// Type 0, no payload: motors off, controllers disabled.
[[nodiscard]] Packet encode_stop_setpoint();

struct VelocityWorldSetpoint {
  float vx_mps = 0.0F;  // world frame
  float vy_mps = 0.0F;
  float vz_mps = 0.0F;
  float yaw_rate_ccw_dps = 0.0F;
};
[[nodiscard]] Packet encode_velocity_world(const VelocityWorldSetpoint& s, int protocol_version);

struct ZDistanceSetpoint {
  float roll_deg = 0.0F;   // as on the wire (the firmware's attitude frame)
  float pitch_deg = 0.0F;  // as on the wire: not negated (cflib does not either)
  float yaw_rate_ccw_dps = 0.0F;
  float z_m = 0.0F;  // absolute height
};
[[nodiscard]] Packet encode_zdistance(const ZDistanceSetpoint& s, int protocol_version);

struct HoverSetpoint {
  float vx_mps = 0.0F;  // body frame, forward
  float vy_mps = 0.0F;  // body frame, left
  float yaw_rate_ccw_dps = 0.0F;
  float z_m = 0.0F;  // absolute height
};
[[nodiscard]] Packet encode_hover(const HoverSetpoint& s, int protocol_version);

// Type 6. Scaled to i16 and saturated: mm, mm/s, mm/s², milli-rad/s (the firmware converts the
// rates to deg/s; cflib's degrees × 1000 is a known bug).
struct FullStateSetpoint {
  std::array<float, 3> position_m{};
  std::array<float, 3> velocity_mps{};
  std::array<float, 3> acceleration_mps2{};
  Quaternion attitude;                     // absolute
  std::array<float, 3> body_rate_radps{};  // roll, pitch, yaw rates
};
[[nodiscard]] Packet encode_full_state(const FullStateSetpoint& s);

// Type 7 (absolute position and yaw).
struct PositionSetpoint {
  float x_m = 0.0F;
  float y_m = 0.0F;
  float z_m = 0.0F;
  float yaw_deg = 0.0F;
};
[[nodiscard]] Packet encode_position(const PositionSetpoint& s);

// Type 11, protocol >= 10 only: roll, pitch, yaw rate and raw thrust without the thrust lock.
struct ManualSetpoint {
  float roll_deg = 0.0F;   // deg, or deg/s with rate_mode
  float pitch_deg = 0.0F;  // as on the wire
  float yaw_rate_ccw_dps = 0.0F;
  std::uint16_t thrust = 0;
  bool rate_mode = false;
};
[[nodiscard]] Packet encode_manual(const ManualSetpoint& s);

// The decoded view of any generic setpoint, with the type byte and the payload length checked
// exactly as the firmware does (for the fake vehicle, the simulator and tests). Yaw rates of the
// legacy types are turned back to counter-clockwise.
struct GenericSetpoint {
  SetpointType type = SetpointType::kStop;
  // The four floats of types 1/2/5/7/8/9/10 in wire order; manual: roll, pitch, yaw rate.
  std::array<float, 4> values{};
  FullStateSetpoint full_state;  // type 6
  std::uint16_t thrust = 0;      // type 11
  bool rate_mode = false;        // type 11
};
[[nodiscard]] Decoded<GenericSetpoint> decode_generic_setpoint(const Packet& p);

// Port 7 channel 1: type 0 + u32 remain-valid milliseconds (ignored by current firmware). Hands
// control back to the high-level commander instead of letting setpoints time out.
[[nodiscard]] Packet encode_notify_setpoints_stop(std::uint32_t remain_valid_ms = 0);

}  // namespace fbpf::core::proto::crtp
