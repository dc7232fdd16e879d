#include "core/control/inner_loops.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fbpf::core::control {

double wrap_angle(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double a = std::fmod(angle_rad + std::numbers::pi, kTwoPi);
  if (a <= 0.0) {
    a += kTwoPi;
  }
  return a - std::numbers::pi;
}

double yaw_hold_rate(const VehicleParams& vehicle, double yaw_sp_rad, double yaw_rad) {
  return std::clamp(vehicle.yaw_kp_per_s * wrap_angle(yaw_sp_rad - yaw_rad),
                    -vehicle.max_yaw_rate_rad_s, vehicle.max_yaw_rate_rad_s);
}

InnerLoops::InnerLoops(const ControlParams& params)
    : vehicle_(params.vehicle),
      altitude_(params.altitude),
      vx_(params.velocity_pid),
      vy_(params.velocity_pid),
      vz_(params.vertical_velocity_pid) {}

void InnerLoops::reset() {
  vx_.reset();
  vy_.reset();
  vz_.reset();
}

double InnerLoops::thrust_for(double az_mps2) const {
  return vehicle_.hover_thrust +
         vehicle_.mass_kg * az_mps2 / vehicle_.max_thrust_n * kThrustCommandFull;
}

double InnerLoops::hover_thrust() const {
  return thrust_for(vz_.integral());
}

InnerLoopOutput InnerLoops::update(const InnerLoopInput& in) {
  InnerLoopOutput out;
  Eigen::Vector2d a(vx_.update(in.velocity_sp_mps.x(), in.velocity_mps.x(), in.dt_s),
                    vy_.update(in.velocity_sp_mps.y(), in.velocity_mps.y(), in.dt_s));
  const double a_max = kGravityMps2 * std::tan(vehicle_.max_tilt_rad);
  const double a_norm = a.norm();
  if (a_norm > a_max) {
    a *= a_max / a_norm;  // keep the direction, limit the tilt
  }
  const double c = std::cos(in.yaw_rad);
  const double s = std::sin(in.yaw_rad);
  const double ax_body = c * a.x() + s * a.y();
  const double ay_body = -s * a.x() + c * a.y();
  out.attitude.pitch_rad = std::atan(ax_body / kGravityMps2);
  out.attitude.roll_rad = std::atan(-ay_body * std::cos(out.attitude.pitch_rad) / kGravityMps2);
  out.attitude.yaw_rate_rad_s = yaw_hold_rate(vehicle_, in.yaw_sp_rad, in.yaw_rad);

  const double vz_sp = std::clamp(in.vz_sp_mps + altitude_.kp_per_s * (in.z_sp_m - in.z_m),
                                  -altitude_.max_speed_mps, altitude_.max_speed_mps);
  const double az = vz_.update(vz_sp, in.velocity_mps.z(), in.dt_s);
  out.acceleration_sp_mps2 = Eigen::Vector3d(a.x(), a.y(), az);
  const double tilt = std::cos(out.attitude.roll_rad) * std::cos(out.attitude.pitch_rad);
  const double thrust = std::clamp(thrust_for(az) / tilt, vehicle_.thrust_min, vehicle_.thrust_max);
  out.thrust = static_cast<std::uint16_t>(std::lround(thrust));
  return out;
}

}  // namespace fbpf::core::control
