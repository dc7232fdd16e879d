#include "core/control/output_stage.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/control/goal_controller.hpp"

namespace fbpf::core::control {

namespace {

Eigen::Vector2d xy(const Eigen::Vector3d& v) {
  return v.head<2>();
}

void fill_pose(const VehicleEstimate& vehicle, PoseInput& pose) {
  pose.valid = vehicle.pose_fresh;
  pose.stamp_ns = vehicle.pose_stamp_ns;
  pose.position_m = vehicle.position_m;
  pose.q_world_body = vehicle.q_world_body;
}

}  // namespace

OutputStage::OutputStage(const ControlParams& params, CommandShaper shaper)
    : params_(params), shaper_(std::move(shaper)), loops_(params) {}

void OutputStage::produce(const Guidance& guidance, const VehicleEstimate& vehicle,
                          const FeatureInput& features, double dt_s, Setpoint& sp, Telemetry& tm) {
  tm.dt_s = dt_s;
  tm.position_m = vehicle.position_m;
  tm.velocity_mps = vehicle.velocity_mps;
  tm.yaw_rad = vehicle.yaw_rad;
  tm.lambda = shaper_.lambda();
  fill_pose(vehicle, sp.pose);
  const bool blind = guidance.kind == GuidanceKind::kBlindDescent;
  if (blind && !blind_) {
    blind_hover_thrust_ = loops_.hover_thrust();
  }
  blind_ = blind;
  switch (guidance.kind) {
    case GuidanceKind::kMotorsOff:
      motors_off(sp);
      break;
    case GuidanceKind::kBlindDescent:
      blind_output(guidance, sp, tm);
      break;
    case GuidanceKind::kHold:
    case GuidanceKind::kNavigate:
      flying_output(guidance, vehicle, features, dt_s, sp, tm);
      break;
  }
  tm.hover_thrust = loops_.hover_thrust();
}

Eigen::Vector2d OutputStage::hold_velocity(const Eigen::Vector2d& target_xy_m,
                                           const VehicleEstimate& vehicle) const {
  Eigen::Vector2d v = params_.position.kp_per_s * (target_xy_m - xy(vehicle.position_m));
  const double n = v.norm();
  if (n > params_.position.max_speed_mps) {
    v *= params_.position.max_speed_mps / n;
  }
  return v;
}

void OutputStage::motors_off(Setpoint& sp) const {
  sp.kind = params_.output_mode == OutputMode::kRpyt ? SetpointKind::kRpyt : SetpointKind::kStop;
  sp.attitude = AttitudeCommand{};
  sp.thrust = 0;
}

void OutputStage::blind_output(const Guidance& g, Setpoint& sp, Telemetry& tm) {
  const double since = g.blind_elapsed_s;
  const FailsafeParams& f = params_.failsafe;
  if (params_.output_mode == OutputMode::kVelocityWorld) {
    sp.kind = SetpointKind::kVelocityWorld;
    sp.velocity = VelocityCommand{};
    const double v =
        since < g.blind_accel_s ? f.blind_descent_accel_mps2 * since : f.blind_descent_speed_mps;
    sp.velocity.vz_mps = -v;
    tm.velocity_sp_mps = Eigen::Vector3d(0.0, 0.0, -v);
    return;
  }
  // Level attitude; thrust for −a while accelerating, then the hover estimate (constant
  // descent speed); the state machine turns the motors off when the descent's time is over.
  const double az = since < g.blind_accel_s ? -f.blind_descent_accel_mps2 : 0.0;
  const double thrust = std::clamp(blind_hover_thrust_ * (1.0 + az / kGravityMps2),
                                   params_.vehicle.thrust_min, params_.vehicle.thrust_max);
  sp.kind = SetpointKind::kRpyt;
  sp.attitude = AttitudeCommand{};
  sp.thrust = static_cast<std::uint16_t>(std::lround(thrust));
  tm.acceleration_sp_mps2 = Eigen::Vector3d(0.0, 0.0, az);
}

void OutputStage::flying_output(const Guidance& g, const VehicleEstimate& vehicle,
                                const FeatureInput& features, double dt_s, Setpoint& sp,
                                Telemetry& tm) {
  const Eigen::Vector2d v_sp = g.kind == GuidanceKind::kNavigate
                                   ? navigate(g.target_xy_m, vehicle, features, dt_s, tm)
                                   : hold_velocity(g.target_xy_m, vehicle);
  tm.position_sp_m = Eigen::Vector3d(g.target_xy_m.x(), g.target_xy_m.y(), g.z_sp_m);
  const double z = vehicle.position_m.z();
  if (params_.output_mode == OutputMode::kVelocityWorld) {
    // The onboard controller tracks velocity; altitude by the cascade's P law on the ramp.
    const double vz = std::clamp(g.vz_sp_mps + params_.altitude.kp_per_s * (g.z_sp_m - z),
                                 -params_.altitude.max_speed_mps, params_.altitude.max_speed_mps);
    sp.kind = SetpointKind::kVelocityWorld;
    sp.velocity.vx_mps = v_sp.x();
    sp.velocity.vy_mps = v_sp.y();
    sp.velocity.vz_mps = vz;
    sp.velocity.yaw_rate_rad_s = yaw_hold_rate(params_.vehicle, g.yaw_sp_rad, vehicle.yaw_rad);
    tm.velocity_sp_mps = Eigen::Vector3d(v_sp.x(), v_sp.y(), vz);
    return;
  }
  const InnerLoopOutput loop = loops_.update({.velocity_sp_mps = v_sp,
                                              .z_sp_m = g.z_sp_m,
                                              .vz_sp_mps = g.vz_sp_mps,
                                              .velocity_mps = vehicle.velocity_mps,
                                              .z_m = z,
                                              .yaw_rad = vehicle.yaw_rad,
                                              .yaw_sp_rad = g.yaw_sp_rad,
                                              .dt_s = dt_s});
  sp.kind = SetpointKind::kRpyt;
  sp.attitude = loop.attitude;
  sp.thrust = loop.thrust;
  tm.velocity_sp_mps = Eigen::Vector3d(v_sp.x(), v_sp.y(), g.vz_sp_mps);
  tm.acceleration_sp_mps2 = loop.acceleration_sp_mps2;
}

Eigen::Vector2d OutputStage::navigate(const Eigen::Vector2d& goal_xy_m,
                                      const VehicleEstimate& vehicle, const FeatureInput& features,
                                      double dt_s, Telemetry& tm) {
  const GoalVelocity g = goal_velocity(params_.goal, xy(vehicle.position_m), goal_xy_m);
  const ShapedCommand shaped =
      shaper_.shape({.goal_velocity_mps = g.v_mps,
                     .yaw_rad = vehicle.yaw_rad,
                     .features = features.use ? features.features : std::span<const pf::Feature>{},
                     .inlier_count = features.inlier_count,
                     .goal_only = !features.use,
                     .velocity_mps = xy(vehicle.velocity_mps),
                     .dt_s = dt_s});
  tm.goal_velocity_mps = g.v_mps;
  tm.goal_distance_m = g.distance_m;
  tm.feature_action = shaped.feature_action;
  tm.feature_present = shaped.feature_present;
  tm.blended = shaped.blended;
  tm.lambda = shaped.lambda;
  tm.progress_mps = shaped.progress_mps;
  return shaped.v_mps;
}

}  // namespace fbpf::core::control
