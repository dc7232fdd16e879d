// The 100 Hz flight controller: flight state machine, goal controller, command shaping with the
// Feature Based Potential Field, velocity/altitude loops and failsafes, as one pure step:
//
//   step(t_ns, pose, vision, command) → (setpoint, state, sub-state, events)
//
// It composes three units: the failsafe monitors (core/control/failsafe_monitors.hpp), the
// state machine (core/control/flight_state_machine.hpp) and the output stage
// (core/control/output_stage.hpp); what it keeps itself is the clock and the inputs.
//
// Time is an input (CLOCK_MONOTONIC ns, or any monotonic clock the inputs share), so a flight
// replays exactly. Nothing in step() allocates, locks, throws or logs.
//
// Frames and units: world x, y, z in metres with z up; yaw in rad counter-clockwise from +x;
// velocities m/s. Image features in undistorted pixels (u right, v down). The pose input and the
// setpoint, with their units and signs, are in core/control/setpoint.hpp.
//
// Thread context: a FlightController is thread-bound (the control thread); create() is for
// start-up (it may allocate).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/common/expected.hpp"
#include "core/control/flight_state.hpp"
#include "core/control/params.hpp"
#include "core/control/setpoint.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "core/fbpf/params.hpp"
#include "core/fbpf/potential_field.hpp"

namespace fbpf::core::control {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// The tracker's latest result. `features` is read during step() only.
struct VisionInput {
  bool valid = false;         // false: no frame processed yet
  std::int64_t stamp_ns = 0;  // capture time of the frame
  // Features in undistorted pixels; outliers (inlier = false) are only charged when the
  // field's repulsion is on.
  std::span<const pf::Feature> features;
  // Inliers of the frame's two-view test: judges "vision lost".
  std::size_t inlier_count = 0;
};

// What the vehicle itself reports (the daemon reads it over the CRTP log, docs/daemon.md), and
// the radio link's liveness. The defaults (nothing known) disable the battery and link
// failsafes.
struct VehicleInput {
  bool has_battery = false;           // a pm.vbat / pm.state reading arrived
  std::int64_t battery_stamp_ns = 0;  // when it arrived (the controller's clock)
  double battery_v = 0.0;             // pm.vbat
  std::int8_t pm_state = 0;           // pm.state: the firmware's PMStates (failsafe_monitors.hpp)
  bool has_link = false;              // a radio link exists
  std::int64_t link_alive_ns = 0;     // its last delivery (an ack or a downlink packet); 0: none
};

struct Command {
  CommandKind kind = CommandKind::kNone;
  std::uint32_t id = 0;                                        // echoed in the accept/reject event
  double height_m = std::numeric_limits<double>::quiet_NaN();  // kTakeOff, above ground
  Vec2 goal_xy_m = Vec2::Zero();                               // kGoTo, world
  double z_m = std::numeric_limits<double>::quiet_NaN();       // kGoTo, world height
};

// What the controller computed, for telemetry and the experiment's metrics.
struct Telemetry {
  double dt_s = 0.0;                 // the (clamped) step used by the loops
  Vec3 position_m = Vec3::Zero();    // last accepted pose
  Vec3 velocity_mps = Vec3::Zero();  // estimated
  double yaw_rad = 0.0;
  Vec3 position_sp_m = Vec3::Zero();         // hold / altitude target
  Vec2 goal_velocity_mps = Vec2::Zero();     // v_g (world)
  Vec2 feature_action = Vec2::Zero();        // low-passed v̄_f mapped to world, unit or zero
  bool feature_present = false;              // v̄_f defined this step
  Vec2 blended = Vec2::Zero();               // v̄ (world), |v̄| ≤ 1
  Vec3 velocity_sp_mps = Vec3::Zero();       // what the velocity loop tracks
  Vec3 acceleration_sp_mps2 = Vec3::Zero();  // the loops' output (RPYT mode)
  double lambda = 0.0;                       // λ used this step
  double goal_distance_m = 0.0;
  double progress_mps = 0.0;  // low-passed velocity along the goal direction
  double hover_thrust = 0.0;  // hover estimate incl. the altitude integrator
};

struct StepOutput {
  Setpoint setpoint;
  FlightState state = FlightState::kIdle;
  FlightSubState sub_state = FlightSubState::kNone;  // what `state` is doing, when it says
  std::uint32_t failsafes = 0;                       // failsafe_bit(...) of every active failsafe
  EventList events;
  Telemetry telemetry;
};

class FlightController {
 public:
  // Fails, naming the field, when a parameter is out of range (validate() of each).
  // `image_body` maps image directions to the body frame (camera matrix and mounting).
  static Expected<FlightController> create(const ControlParams& params,
                                           const pf::FieldParams& field,
                                           const pf::ImageBodyMap& image_body);

  // One control step at time t_ns (monotonic; the first call starts the clock). `pose` and
  // `vision` are the latest values (possibly repeated or old: their stamps decide freshness),
  // `command` at most one operator command (kind kNone for none).
  // `vehicle`: the battery and the link (VehicleInput; the default knows neither).
  [[nodiscard]] StepOutput step(std::int64_t t_ns, const PoseInput& pose, const VisionInput& vision,
                                const Command& command, const VehicleInput& vehicle = {});

  // In-flight tuning: the goal law (cruise speed, slow-down radius, minimum speed; the goal
  // radius too) and the field's parameters, validated as create() validates them; on an error
  // nothing changes. Takes effect at the next step(). No allocation (the control thread).
  [[nodiscard]] Expected<void> retune(const GoalParams& goal, const pf::FieldParams& field);
  // The field's parameters in force.
  [[nodiscard]] const pf::FieldParams& field() const;

  [[nodiscard]] FlightState state() const;
  [[nodiscard]] FlightSubState sub_state() const;
  [[nodiscard]] const ControlParams& params() const;

  FlightController(FlightController&&) noexcept;
  FlightController& operator=(FlightController&&) noexcept;
  ~FlightController();

 private:
  struct Impl;
  explicit FlightController(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbpf::core::control
