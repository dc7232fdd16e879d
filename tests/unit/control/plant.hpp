// A simple quadrotor plant for the controller's tests: point mass, thrust from the 16-bit
// command (linear, as VehicleParams says), attitude following the setpoint's attitude with a
// first-order lag, yaw integrating the yaw rate, the floor at z = 0, the firmware's thrust
// lock (a zero-thrust packet unlocks). Integrated at 1 kHz by explicit Euler.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "core/control/flight_controller.hpp"

namespace fbpf::core::control::testing {

struct PlantParams {
  double mass_kg = 0.032;
  double max_thrust_n = 0.60;
  double attitude_tau_s = 0.05;
  double thrust_tau_s = 0.02;
  double drag_per_s = 0.1;    // linear drag coefficient / mass
  double thrust_scale = 1.0;  // < 1: the vehicle is heavier than the controller thinks
};

class Plant {
 public:
  explicit Plant(const PlantParams& p = {}) : p_(p) {}

  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_mps = Vec3::Zero();
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
  double thrust_n = 0.0;
  bool unlocked = false;
  Vec3 disturbance_mps2 = Vec3::Zero();
  double floor_z_m = 0.0;  // the surface under the vehicle (raise it: an obstacle slid under)

  // Advances by dt under the setpoint (right-hand attitude, raw thrust).
  void advance(const Setpoint& sp, double dt_s) {
    AttitudeCommand cmd;
    double thrust_cmd = 0.0;
    if (sp.kind == SetpointKind::kRpyt) {
      cmd = sp.attitude;
      if (sp.thrust == 0) {
        unlocked = true;
      }
      thrust_cmd = (unlocked && sp.thrust >= 1000) ? std::min(sp.thrust, kMaxCmd) : 0;
    }
    const double target_n = thrust_cmd / 65535.0 * p_.max_thrust_n * p_.thrust_scale;
    thrust_n += (target_n - thrust_n) * std::min(1.0, dt_s / p_.thrust_tau_s);
    const double k = std::min(1.0, dt_s / p_.attitude_tau_s);
    roll_rad += (cmd.roll_rad - roll_rad) * k;
    pitch_rad += (cmd.pitch_rad - pitch_rad) * k;
    yaw_rad += cmd.yaw_rate_rad_s * dt_s;
    const Eigen::Matrix3d r = orientation().toRotationMatrix();
    Vec3 a = r * Vec3(0.0, 0.0, thrust_n / p_.mass_kg) - Vec3(0.0, 0.0, kGravityMps2) -
             p_.drag_per_s * velocity_mps + disturbance_mps2;
    const bool on_floor = position_m.z() <= floor_z_m;
    if (on_floor && a.z() <= 0.0) {
      a = Vec3::Zero();
      velocity_mps = Vec3::Zero();
    }
    velocity_mps += a * dt_s;
    position_m += velocity_mps * dt_s;
    if (position_m.z() < floor_z_m) {
      touchdown_speed_mps = std::max(touchdown_speed_mps, -velocity_mps.z());
      position_m.z() = floor_z_m;
      velocity_mps = Vec3::Zero();
    }
  }

  [[nodiscard]] Eigen::Quaterniond orientation() const {
    return Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Vec3::UnitY()) *
           Eigen::AngleAxisd(roll_rad, Vec3::UnitX());
  }

  [[nodiscard]] PoseInput pose(std::int64_t stamp_ns) const {
    PoseInput pose;
    pose.valid = true;
    pose.stamp_ns = stamp_ns;
    pose.position_m = position_m;
    pose.q_world_body = orientation();
    return pose;
  }

  double touchdown_speed_mps = 0.0;

 private:
  static constexpr std::uint16_t kMaxCmd = 60000;
  PlantParams p_;
};

}  // namespace fbpf::core::control::testing
