// A Crazyflie-like quadrotor (about 32 g with the camera) flown by the attitude setpoint its
// firmware runs (core/sim/crazyflie_firmware.hpp reads it from the CRTP bytes):
// thrust from the 16-bit command through a quadratic motor curve and a first-order motor lag;
// roll and pitch follow their setpoints with a first-order lag and a rate limit (the onboard
// attitude loop); yaw follows the yaw-rate setpoint with a lag; linear drag; the floor stops it.
// Integrated with a fixed step (default 1 kHz, at least 500 Hz).
//
// The target's angles have right-hand signs (core/control/setpoint.hpp): roll > 0 puts the right
// side down (accelerates towards −y body), pitch > 0 the nose (towards +x body), yaw rate > 0
// turns counter-clockwise seen from above. World frame: x, y on the floor, z up; body frame:
// x forward, y left, z up.
// Thread context: thread-bound (one per trial); step() is allocation-free.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "core/common/expected.hpp"

namespace fbpf::core::sim {

struct QuadrotorParams {
  double mass_kg = 0.032;
  double gravity_mps2 = 9.81;
  // Total thrust at full command (4 motors), N. A Crazyflie 2.1 with stock motors gives about
  // 4 × 0.15 N.
  double max_thrust_n = 0.60;
  // Thrust curve: T = max · (a·c + (1 − a)·c²), c = command / 65535.
  // 1 is the linear model core/control assumes; 0.8 keeps a real motor's curvature, so that
  // the controller's hover-thrust estimate is off by a few percent as on a real vehicle.
  double thrust_linear_share = 0.8;
  double motor_time_constant_s = 0.02;
  double attitude_time_constant_s = 0.06;
  double max_tilt_rate_radps = 6.0;
  double max_tilt_rad = 0.5;
  double yaw_time_constant_s = 0.05;
  // Linear drag force per velocity, N·s/m, horizontal and vertical.
  double drag_xy_nspm = 0.010;
  double drag_z_nspm = 0.012;
  double step_s = 0.001;
};

[[nodiscard]] Expected<void> validate(const QuadrotorParams& params);

// What the onboard attitude loop tracks, right-hand signs (see the top of this file), and the
// motor command the firmware passes on (its thrust rules already applied).
struct AttitudeTarget {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
  std::uint16_t thrust = 0;
};

struct QuadrotorState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  // Attitude as Z-Y-X Euler angles in the z-up world (roll about x: right side down positive;
  // pitch about y: nose down positive; yaw about z: counter-clockwise positive), the signs of
  // AttitudeTarget. This is the sim's truth state; motion capture measures it (core/sim/mocap.hpp).
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
  double thrust_n = 0.0;
};

class Quadrotor {
 public:
  static Expected<Quadrotor> create(const QuadrotorParams& params, const QuadrotorState& initial);

  // Advances by `duration_s`, in fixed steps of params.step_s (the remainder carried over), with
  // the target held.
  void advance(const AttitudeTarget& target, double duration_s);

  [[nodiscard]] const QuadrotorState& state() const { return state_; }
  [[nodiscard]] const QuadrotorParams& params() const { return params_; }
  // R_world_body from the state's Euler angles.
  [[nodiscard]] Eigen::Matrix3d rotation() const;
  // The steady thrust command that holds the vehicle level against gravity.
  [[nodiscard]] std::uint16_t hover_command() const;
  // Thrust in N that a command gives in steady state.
  [[nodiscard]] double thrust_of_command(std::uint16_t command) const;

 private:
  Quadrotor(const QuadrotorParams& params, const QuadrotorState& initial);
  void step(const AttitudeTarget& target, double dt);

  QuadrotorParams params_;
  QuadrotorState state_;
  double carry_s_ = 0.0;
};

// R_world_body of Z-Y-X Euler angles with the conventions of QuadrotorState.
[[nodiscard]] Eigen::Matrix3d rotation_from_euler(double roll_rad, double pitch_rad,
                                                  double yaw_rad);

}  // namespace fbpf::core::sim
