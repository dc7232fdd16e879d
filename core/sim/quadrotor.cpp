#include "core/sim/quadrotor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "core/common/units.hpp"

namespace fbpf::core::sim {

namespace {
constexpr double kMinIntegrationRateHz = 500.0;

// First-order approach to `target` with time constant tau and a rate limit.
double lag(double value, double target, double tau_s, double max_rate, double dt) {
  const double rate = std::clamp((target - value) / tau_s, -max_rate, max_rate);
  return value + rate * dt;
}
}  // namespace

Expected<void> validate(const QuadrotorParams& p) {
  if (!(p.mass_kg > 0.0)) return make_error("mass_kg must be > 0", "mass_kg");
  if (!(p.max_thrust_n > p.mass_kg * p.gravity_mps2)) {
    return make_error("max_thrust_n must exceed the weight", "max_thrust_n");
  }
  if (!(p.thrust_linear_share >= 0.0 && p.thrust_linear_share <= 1.0)) {
    return make_error("thrust_linear_share must be in [0, 1]", "thrust_linear_share");
  }
  if (!(p.step_s > 0.0 && p.step_s <= 1.0 / kMinIntegrationRateHz)) {
    return make_error("step_s must be in (0, 2 ms]: the dynamics run at 500 Hz or faster",
                      "step_s");
  }
  if (!(p.motor_time_constant_s > 0.0 && p.attitude_time_constant_s > 0.0 &&
        p.yaw_time_constant_s > 0.0 && p.max_tilt_rate_radps > 0.0 && p.max_tilt_rad > 0.0)) {
    return make_error("time constants, rate and tilt limits must be > 0");
  }
  if (!(p.drag_xy_nspm >= 0.0 && p.drag_z_nspm >= 0.0)) {
    return make_error("drag must be >= 0");
  }
  return {};
}

Eigen::Matrix3d rotation_from_euler(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Expected<Quadrotor> Quadrotor::create(const QuadrotorParams& params,
                                      const QuadrotorState& initial) {
  if (auto ok = validate(params); !ok) {
    return Unexpected(ok.error());
  }
  return Quadrotor(params, initial);
}

Quadrotor::Quadrotor(const QuadrotorParams& params, const QuadrotorState& initial)
    : params_(params), state_(initial) {}

Eigen::Matrix3d Quadrotor::rotation() const {
  return rotation_from_euler(state_.roll_rad, state_.pitch_rad, state_.yaw_rad);
}

double Quadrotor::thrust_of_command(std::uint16_t command) const {
  const double c = static_cast<double>(command) / 65535.0;
  const double a = params_.thrust_linear_share;
  return params_.max_thrust_n * (a * c + (1.0 - a) * c * c);
}

std::uint16_t Quadrotor::hover_command() const {
  // Solve (1 − a)c² + a·c − w/max = 0 for c.
  const double a = params_.thrust_linear_share;
  const double w = params_.mass_kg * params_.gravity_mps2 / params_.max_thrust_n;
  const double c = a == 1.0 ? w : (-a + std::sqrt(a * a + 4.0 * (1.0 - a) * w)) / (2.0 * (1.0 - a));
  return static_cast<std::uint16_t>(std::lround(c * 65535.0));
}

void Quadrotor::advance(const AttitudeTarget& target, double duration_s) {
  carry_s_ += duration_s;
  const double dt = params_.step_s;
  while (carry_s_ >= dt * (1.0 - 1e-9)) {
    step(target, dt);
    carry_s_ -= dt;
  }
}

void Quadrotor::step(const AttitudeTarget& sp, double dt) {
  const QuadrotorParams& p = params_;
  QuadrotorState& s = state_;
  const double roll_target = std::clamp(sp.roll_rad, -p.max_tilt_rad, p.max_tilt_rad);
  const double pitch_target = std::clamp(sp.pitch_rad, -p.max_tilt_rad, p.max_tilt_rad);
  s.roll_rad = lag(s.roll_rad, roll_target, p.attitude_time_constant_s, p.max_tilt_rate_radps, dt);
  s.pitch_rad =
      lag(s.pitch_rad, pitch_target, p.attitude_time_constant_s, p.max_tilt_rate_radps, dt);
  s.yaw_rad += sp.yaw_rate_rad_s * dt;
  s.yaw_rad = std::remainder(s.yaw_rad, 2.0 * std::numbers::pi);
  const double thrust_target = thrust_of_command(sp.thrust);
  s.thrust_n += (thrust_target - s.thrust_n) * std::min(dt / p.motor_time_constant_s, 1.0);

  // +roll (right side down) is the positive rotation about body x when y points left: the
  // thrust axis tilts towards −y. +pitch (nose down) is positive about body y: towards +x.
  const Eigen::Matrix3d r = rotation_from_euler(s.roll_rad, s.pitch_rad, s.yaw_rad);
  const Eigen::Vector3d thrust_w = r.col(2) * s.thrust_n;
  const Eigen::Vector3d drag(-p.drag_xy_nspm * s.velocity_mps.x(),
                             -p.drag_xy_nspm * s.velocity_mps.y(),
                             -p.drag_z_nspm * s.velocity_mps.z());
  const Eigen::Vector3d accel =
      (thrust_w + drag) / p.mass_kg - Eigen::Vector3d(0.0, 0.0, p.gravity_mps2);
  // Semi-implicit Euler.
  s.velocity_mps += accel * dt;
  s.position_m += s.velocity_mps * dt;
  if (s.position_m.z() <= 0.0) {  // on the floor
    s.position_m.z() = 0.0;
    s.velocity_mps = s.velocity_mps.z() < 0.0 ? Eigen::Vector3d::Zero() : s.velocity_mps;
  }
}

}  // namespace fbpf::core::sim
