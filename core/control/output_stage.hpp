// The flight controller's output stage: what the state machine asks for (Guidance) → the
// setpoint streamed to the Crazyflie. Position hold (P law), navigation (goal law and the
// command shaper with the field), then either the inner loops → attitude and thrust (RPYT) or
// the velocity setpoint with the external pose (velocity_world); the blind descent's level
// attitude and timed thrust; motors off on the ground.
// Thread context: thread-bound (owned by one controller); no allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/control/command_shaper.hpp"
#include "core/control/flight_controller.hpp"
#include "core/control/flight_state_machine.hpp"
#include "core/control/inner_loops.hpp"
#include "core/control/params.hpp"
#include "core/control/setpoint.hpp"

namespace fbpf::core::control {

// The vehicle as the controller knows it this step.
struct VehicleEstimate {
  bool pose_fresh = false;
  std::int64_t pose_stamp_ns = 0;  // of the last accepted pose
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();
  double yaw_rad = 0.0;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
};

// The vision result navigation may use this step.
struct FeatureInput {
  bool use = false;  // fresh and not lost: otherwise the goal alone (λ = 1)
  std::span<const pf::Feature> features;
  std::size_t inlier_count = 0;
};

class OutputStage {
 public:
  OutputStage(const ControlParams& params, CommandShaper shaper);

  // Restart the loops' integrators (a take-off) or the shaper (a navigation).
  void reset_loops() { loops_.reset(); }
  void reset_shaper() { shaper_.reset(); }
  // In-flight tuning (FlightController::retune): the goal law's parameters and the field's.
  [[nodiscard]] Expected<void> retune(const GoalParams& goal, const pf::FieldParams& field) {
    if (auto ok = shaper_.retune(field); !ok) {
      return ok;
    }
    params_.goal = goal;
    return {};
  }
  [[nodiscard]] const pf::FieldParams& field() const { return shaper_.field(); }

  // Fills the setpoint and the telemetry this step's guidance calls for.
  void produce(const Guidance& guidance, const VehicleEstimate& vehicle,
               const FeatureInput& features, double dt_s, Setpoint& sp, Telemetry& tm);

 private:
  [[nodiscard]] Eigen::Vector2d hold_velocity(const Eigen::Vector2d& target_xy_m,
                                              const VehicleEstimate& vehicle) const;
  [[nodiscard]] Eigen::Vector2d navigate(const Eigen::Vector2d& goal_xy_m,
                                         const VehicleEstimate& vehicle,
                                         const FeatureInput& features, double dt_s, Telemetry& tm);
  void motors_off(Setpoint& sp) const;
  void blind_output(const Guidance& g, Setpoint& sp, Telemetry& tm);
  void flying_output(const Guidance& g, const VehicleEstimate& vehicle,
                     const FeatureInput& features, double dt_s, Setpoint& sp, Telemetry& tm);

  ControlParams params_;
  CommandShaper shaper_;
  InnerLoops loops_;
  // The hover command when the blind descent began (its thrust is relative to it).
  bool blind_ = false;
  double blind_hover_thrust_ = 0.0;
};

}  // namespace fbpf::core::control
