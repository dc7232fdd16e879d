// What the controller reads and writes at its edges, in physical units and right-hand signs.
// The wire forms belong to their protocols: the CRTP packets to core/proto/crtp, built from a
// Setpoint by the one adapter core/adapters/setpoint_packets.hpp, which documents the sign chain
// from these fields to the bytes and the firmware; the motion-capture measurement to
// core/common/mocap_pose.hpp, turned into a PoseInput by core/adapters/pose_input.hpp.
//
// Frames. World: x, y horizontal in metres, z up, yaw counter-clockwise from +x seen from
// above (rad). Body: the Crazyflie's, x forward (nose), y left, z up. Attitude angles are
// rotations about the body axes by the right-hand rule: roll > 0 lowers the right side
// (accelerates towards −y body), pitch > 0 lowers the nose (accelerates towards +x body), yaw
// rate > 0 turns counter-clockwise seen from above.
// Thread context: plain data, reentrant.
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace fbpf::core::control {

// The vehicle's pose from motion capture (or the simulator), world frame.
struct PoseInput {
  bool valid = false;         // false: no pose has arrived yet (in a Setpoint: none fresh)
  std::int64_t stamp_ns = 0;  // when the pose was measured, same clock as t_ns
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();
  // Optional velocity (world, m/s); otherwise the controller differentiates positions.
  bool has_velocity = false;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
};

// An attitude command with right-hand signs (see above), radians.
struct AttitudeCommand {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
};

// A velocity command in the world frame for the onboard velocity controller.
struct VelocityCommand {
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double vz_mps = 0.0;
  double yaw_rate_rad_s = 0.0;  // counter-clockwise positive
};

enum class SetpointKind : std::uint8_t {
  kRpyt,           // `attitude` and `thrust` (thrust 0 is the unlock / motors-off setpoint)
  kVelocityWorld,  // `velocity`, with `pose` streamed to the onboard estimator when valid
  kStop,           // motors off
};

// One tick's setpoint. The caller sends it every tick (100 Hz), far inside the firmware's
// 500 ms watchdog; step() produces one on every call, in every state.
struct Setpoint {
  SetpointKind kind = SetpointKind::kRpyt;
  AttitudeCommand attitude;
  // Raw motor command 0..65535 (the firmware's RPYT thrust; it caps at 60000, zeroes < 1000).
  std::uint16_t thrust = 0;
  VelocityCommand velocity;
  PoseInput pose;  // the controller's last accepted pose; valid only while fresh
};

}  // namespace fbpf::core::control
