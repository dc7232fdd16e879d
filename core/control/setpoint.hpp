// What the controller streams to the Crazyflie, field for field as the wire carries it, and the
// sign conventions that connect those fields to physical attitudes.
//
// Frames. World: x, y horizontal in metres, z up, yaw counter-clockwise from +x seen from
// above (rad). Body: the Crazyflie's, x forward (nose), y left, z up. "Right-hand" angles below
// are rotations about the body axes by the right-hand rule: roll > 0 lowers the right side,
// pitch > 0 lowers the nose, yaw rate > 0 turns counter-clockwise seen from above.
//
// Legacy RPYT (port 3 ch 0, docs/crtp.md §3.1), as sent on the wire:
//   roll_deg      = +roll (right-hand)      > 0: right side down → accelerates towards −y body
//   pitch_deg     = −pitch (right-hand)     > 0: nose UP → accelerates towards −x body; the
//                   firmware's legacy CF2 body frame inverts pitch, cflib's send_setpoint packs
//                   −pitch for the same reason
//   yaw_rate_dps  = −yaw rate (right-hand)  > 0: clockwise seen from above; the firmware
//                   negates the legacy yaw rate
//   thrust        = 0..60000; the firmware unlocks on a 0, treats < 1000 as 0, caps at 60000.
// Net effect (the sign test): a positive world-x velocity error at yaw 0 gives pitch_deg < 0.
//
// Velocity world (generic setpoint port 7 type 8, protocol ≥ 9): vx, vy, vz in m/s world frame,
// yaw rate in deg/s counter-clockwise positive (type 8 is not negated). Stop = type 0.
// External pose (port 6 ch 1 type 8): position m, quaternion (x, y, z, w) world ← body.
// Thread context: plain data and pure functions, reentrant.
#pragma once

#include <cstdint>

namespace fbpf::core::control {

// The legacy RPYT setpoint in wire units and signs (see above).
struct RpytSetpoint {
  float roll_deg = 0.0F;
  float pitch_deg = 0.0F;
  float yaw_rate_dps = 0.0F;
  std::uint16_t thrust = 0;
};

// The generic velocity_world setpoint (type 8).
struct VelocityWorldSetpoint {
  float vx_mps = 0.0F;
  float vy_mps = 0.0F;
  float vz_mps = 0.0F;
  float yaw_rate_dps = 0.0F;  // counter-clockwise positive
};

// The external pose to stream alongside velocity setpoints (port 6 ch 1 type 8).
struct ExternalPose {
  bool valid = false;  // false: nothing fresh to stream this tick
  float x_m = 0.0F;
  float y_m = 0.0F;
  float z_m = 0.0F;
  float qx = 0.0F;
  float qy = 0.0F;
  float qz = 0.0F;
  float qw = 1.0F;
};

enum class SetpointKind : std::uint8_t {
  kRpyt,           // send `rpyt` (also the zero-thrust unlock / motors-off packet)
  kVelocityWorld,  // send `velocity` and, when valid, `pose`
  kStop,           // send the generic stop (type 0): motors off
};

// One tick's setpoint. The caller sends it every tick (100 Hz), far inside the firmware's
// 500 ms watchdog; step() produces one on every call, in every state.
struct Setpoint {
  SetpointKind kind = SetpointKind::kRpyt;
  RpytSetpoint rpyt;
  VelocityWorldSetpoint velocity;
  ExternalPose pose;
};

// A physical attitude command with right-hand signs (see above), radians.
struct AttitudeCommand {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
};

// Right-hand attitude → RPYT wire fields (degrees, signs as documented above).
[[nodiscard]] RpytSetpoint to_rpyt(const AttitudeCommand& attitude, std::uint16_t thrust);

// RPYT wire fields → right-hand attitude: what a plant model (core/sim) applies.
[[nodiscard]] AttitudeCommand from_rpyt(const RpytSetpoint& rpyt);

}  // namespace fbpf::core::control
