// The inner loops of the RPYT output mode: horizontal velocity PID (per world axis) and
// altitude PID → world acceleration setpoint → tilt (limited) and thrust (hover estimate plus
// correction, clamped), with yaw hold. The conversion uses the vehicle's physical parameters
// (VehicleParams), the same ones the simulator's plant uses:
//
//   a_xy   = PID_v(v_sp − v) per axis, |a_xy| ≤ g·tan(max_tilt)
//   a_b    = R(yaw)ᵀ·a_xy                      body-frame horizontal acceleration
//   pitch  = atan(a_b,x / g)                   right-hand: nose down accelerates +x body
//   roll   = atan(−a_b,y · cos(pitch) / g)     right-hand: right side down accelerates −y body
//   vz_sp  = clamp(ramp rate + kp_z · (z_sp − z), ±altitude.max_speed)   altitude cascade
//   a_z    = PID_vz(vz_sp − vz)
//   thrust = (hover + m·a_z / max_thrust_n · 65535) / (cos roll · cos pitch), clamped
//   yaw rate = clamp(yaw_kp · wrap(yaw_sp − yaw), ±max_yaw_rate)
//
// The vertical velocity integral is the hover-thrust correction: hover_thrust() reports it.
// Thread context: thread-bound (owned by one controller).
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "core/control/params.hpp"
#include "core/control/pid.hpp"
#include "core/control/setpoint.hpp"

namespace fbpf::core::control {

struct InnerLoopInput {
  Eigen::Vector2d velocity_sp_mps = Eigen::Vector2d::Zero();  // world
  double z_sp_m = 0.0;
  double vz_sp_mps = 0.0;  // rate of the z setpoint (ramps), feed-forward
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  // estimated, world
  double z_m = 0.0;
  double yaw_rad = 0.0;
  double yaw_sp_rad = 0.0;
  double dt_s = 0.0;
};

struct InnerLoopOutput {
  AttitudeCommand attitude;
  std::uint16_t thrust = 0;
  Eigen::Vector3d acceleration_sp_mps2 = Eigen::Vector3d::Zero();
};

// Smallest signed angle a − b, in (−π, π].
[[nodiscard]] double wrap_angle(double angle_rad);

// Yaw hold rate, right-hand (counter-clockwise positive), rad/s.
[[nodiscard]] double yaw_hold_rate(const VehicleParams& vehicle, double yaw_sp_rad, double yaw_rad);

class InnerLoops {
 public:
  explicit InnerLoops(const ControlParams& params);

  [[nodiscard]] InnerLoopOutput update(const InnerLoopInput& in);
  // Zeroes the integrators (before a take-off).
  void reset();

  // The hover command including the learned correction (vertical velocity integral).
  [[nodiscard]] double hover_thrust() const;
  // Thrust command for a vertical acceleration a_z at level attitude, unclamped.
  [[nodiscard]] double thrust_for(double az_mps2) const;

 private:
  VehicleParams vehicle_;
  AltitudeParams altitude_;
  Pid vx_;
  Pid vy_;
  Pid vz_;
};

}  // namespace fbpf::core::control
