// control::Setpoint → the CRTP packets to send this tick: the one place where the controller's
// physical units and right-hand signs (core/control/setpoint.hpp) become wire fields.
//
// The sign chain, from the controller to the Crazyflie's attitude (docs/crtp.md §3.1-3.4;
// Bitcraze firmware src/modules/src/crtp_commander_rpyt.c, crtp_commander_generic.c):
//   roll   right-hand (right side down)  → LegacySetpoint.roll_right_down_deg = deg(roll)
//          → wire f32 as is → firmware attitude.roll: right side down.
//   pitch  right-hand (nose down)        → LegacySetpoint.pitch_nose_down_deg = deg(pitch)
//          → the encoder writes −pitch (as cflib's send_setpoint) → the firmware's attitude
//          setpoint is in the legacy CF2 body frame, pitch inverted (positive nose up) → nose
//          down. So a positive world-x velocity error at yaw 0 puts a negative pitch on the wire.
//   yaw    rate right-hand (counter-clockwise seen from above)
//          → LegacySetpoint.yaw_rate_cw_dps = −deg(rate) → wire f32 as is → the firmware negates
//          it ("legacy rate input is inverted") → attitudeRate.yaw counter-clockwise.
//   thrust raw 0..65535 as is; the firmware keeps it 0 until a packet with thrust 0 after boot,
//          zeroes values below 1000 and caps at 60000.
//   velocity world (generic setpoint, port 7): vx, vy, vz m/s as is; yaw rate deg/s
//          counter-clockwise: as is in type 8 for protocol ≥ 9, negated in the legacy type 1 for
//          older firmware (which negates it back).
//   external pose (port 6 ch 1 type 8): position m, quaternion x, y, z, w (world ← body) as is.
// core/sim/crazyflie_firmware.hpp reads the same bytes the way the firmware does; the lockstep
// closed loop (core/sim/closed_loop.hpp) flies every setpoint through both.
// Thread context: pure functions, reentrant; no allocation (the control thread calls it).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/control/setpoint.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "core/proto/crtp/packet.hpp"

namespace fbpf::core::adapters {

namespace crtp = proto::crtp;

// The packets of one tick, in sending order: the setpoint, then (velocity mode, pose fresh) the
// external pose. At most two.
struct TickPackets {
  std::array<crtp::Packet, 2> packets{};
  std::size_t count = 0;
  [[nodiscard]] std::span<const crtp::Packet> view() const& { return {packets.data(), count}; }
  // A temporary's view would dangle (a range-for over `setpoint_packets(...).view()`).
  std::span<const crtp::Packet> view() const&& = delete;
};

// The parts, each with the conversions documented above.
[[nodiscard]] crtp::LegacySetpoint legacy_setpoint(const control::AttitudeCommand& attitude,
                                                   std::uint16_t thrust);
[[nodiscard]] crtp::VelocityWorldSetpoint velocity_world(const control::VelocityCommand& velocity);
[[nodiscard]] crtp::ExternalPose external_pose(const control::PoseInput& pose);

// kRpyt → the legacy RPYT packet; kVelocityWorld → the velocity-world setpoint for
// `protocol_version` (type 8 from protocol 9 on, else type 1) and, when sp.pose is valid, the
// external pose; kStop → the generic stop (type 0).
[[nodiscard]] TickPackets setpoint_packets(const control::Setpoint& sp, int protocol_version);

}  // namespace fbpf::core::adapters
