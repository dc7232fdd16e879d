#include "core/control/flight_controller.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/control/command_shaper.hpp"
#include "core/control/failsafe_monitors.hpp"
#include "core/control/flight_state_machine.hpp"
#include "core/control/low_pass.hpp"
#include "core/control/output_stage.hpp"

namespace fbpf::core::control {

namespace {

// A pose may be stamped this far after the step's time (clock-mapping error of the mid-exposure
// stamp); beyond it, it is from the future and refused.
constexpr std::int64_t kMaxPoseAheadNs = 20'000'000;

// Below this fraction of the hover thrust the vehicle is held up by something else.
constexpr double kLowThrustFraction = 0.5;

double yaw_of(const Eigen::Quaterniond& q) {
  // Heading of the body x axis in the world's horizontal plane (ZYX yaw).
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                    1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

}  // namespace

struct FlightController::Impl {
  Impl(const ControlParams& p, CommandShaper s)
      : params(p),
        velocity_filter(p.shaping.velocity_cutoff_hz, Vec3::Zero()),
        monitors(p.failsafe, p.geofence),
        machine(p),
        output(p, std::move(s)) {}

  ControlParams params;

  // Clock.
  bool started = false;
  std::int64_t t_last_ns = 0;
  std::int64_t t_ns = 0;
  double dt_s = 0.0;

  // The latest accepted inputs.
  bool has_pose = false;
  std::int64_t pose_stamp_ns = 0;
  Vec3 position_m = Vec3::Zero();
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();
  double yaw_rad = 0.0;
  LowPass<Vec3> velocity_filter;
  bool has_vision = false;
  std::int64_t vision_stamp_ns = 0;

  FailsafeMonitors monitors;
  FlightStateMachine machine;
  // The previous step's thrust was low (Situation::thrust_low): for touchdown on an obstacle.
  bool thrust_low = false;
  OutputStage output;

  StepOutput out;

  void push(const Event& e) {
    Event copy = e;
    copy.t_ns = t_ns;
    out.events.push(copy);
  }

  // ---- inputs -----------------------------------------------------------------------------
  void ingest_pose(const PoseInput& pose) {
    if (!pose.valid || (has_pose && pose.stamp_ns == pose_stamp_ns)) {
      return;  // nothing new
    }
    if (pose.stamp_ns > t_ns + kMaxPoseAheadNs) {
      // Not accepted, so it neither counts as fresh nor makes the real poses after it look
      // like time going back.
      push({.kind = EventKind::kInputRejected, .reason = Reason::kFromFuture});
      return;
    }
    if (has_pose && pose.stamp_ns < pose_stamp_ns) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kTimeWentBack});
      return;
    }
    const Eigen::Vector4d q = pose.q_world_body.coeffs();
    if (!pose.position_m.allFinite() || !q.allFinite() || q.norm() < 0.5 ||
        (pose.has_velocity && !pose.velocity_mps.allFinite())) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kNonFinite});
      return;
    }
    if (pose.has_velocity) {
      velocity_filter.reset(pose.velocity_mps);
    } else if (has_pose) {
      const double dt = step_seconds(pose.stamp_ns - pose_stamp_ns);
      // A gap longer than the staleness limit makes the difference meaningless: restart.
      if (pose.stamp_ns - pose_stamp_ns > params.failsafe.pose_stale_ns) {
        velocity_filter.reset(Vec3::Zero());
      } else {
        velocity_filter.update((pose.position_m - position_m) / dt, dt);
      }
    } else {
      velocity_filter.reset(Vec3::Zero());
    }
    has_pose = true;
    pose_stamp_ns = pose.stamp_ns;
    position_m = pose.position_m;
    q_world_body = pose.q_world_body.normalized();
    yaw_rad = yaw_of(q_world_body);
  }

  // True when `vision` is a new result.
  bool ingest_vision(const VisionInput& vision) {
    if (!vision.valid || (has_vision && vision.stamp_ns == vision_stamp_ns)) {
      return false;
    }
    if (has_vision && vision.stamp_ns < vision_stamp_ns) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kTimeWentBack});
      return false;
    }
    has_vision = true;
    vision_stamp_ns = vision.stamp_ns;
    return true;
  }

  // ---- one step ---------------------------------------------------------------------------
  void advance_clock(std::int64_t now_ns) {
    t_ns = now_ns;
    dt_s = 0.0;
    if (!started) {
      started = true;
      machine.start(now_ns);
    } else if (now_ns < t_last_ns) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kTimeWentBack});
      t_ns = t_last_ns;  // time never runs backwards inside the controller
    } else {
      const std::int64_t gap = now_ns - t_last_ns;
      if (gap > params.failsafe.max_step_gap_ns) {
        push({.kind = EventKind::kStepGap});
      }
      dt_s = step_seconds(std::min(gap, params.failsafe.max_step_gap_ns));
    }
    t_last_ns = t_ns;
  }

  void step(std::int64_t now_ns, const PoseInput& pose, const VisionInput& vision,
            const Command& command, const VehicleInput& vehicle) {
    out.events.clear();
    out.setpoint = Setpoint{};
    out.telemetry = Telemetry{};
    advance_clock(now_ns);
    ingest_pose(pose);
    const bool new_vision_frame = ingest_vision(vision);
    monitors.update(t_ns,
                    {.has_pose = has_pose,
                     .pose_stamp_ns = pose_stamp_ns,
                     .position_m = position_m,
                     .has_vision = has_vision,
                     .vision_stamp_ns = vision_stamp_ns,
                     .new_vision_frame = new_vision_frame,
                     .inlier_count = vision.inlier_count,
                     .has_battery = vehicle.has_battery,
                     .battery_stamp_ns = vehicle.battery_stamp_ns,
                     .pm_state = vehicle.pm_state,
                     .has_link = vehicle.has_link,
                     .link_alive_ns = vehicle.link_alive_ns,
                     .airborne = airborne(machine.state())},
                    out.events);
    const FailsafeParams& f = params.failsafe;
    const bool battery_below_takeoff = vehicle.has_battery && f.min_takeoff_voltage_v > 0.0 &&
                                       t_ns - vehicle.battery_stamp_ns <= f.battery_stale_ns &&
                                       !(vehicle.battery_v >= f.min_takeoff_voltage_v);
    const Situation now{.t_ns = t_ns,
                        .position_m = position_m,
                        .yaw_rad = yaw_rad,
                        .pose_fresh = monitors.pose_fresh(),
                        .pose_lost = monitors.active(Failsafe::kPoseStale),
                        .vision_lost = monitors.active(Failsafe::kVisionLost),
                        .geofence_breach = monitors.active(Failsafe::kGeofence),
                        .battery_low = monitors.active(Failsafe::kBatteryLow),
                        .link_lost = monitors.active(Failsafe::kLinkLost),
                        .battery_below_takeoff = battery_below_takeoff,
                        .thrust_low = thrust_low};
    machine.step(command, now, out.events);
    if (machine.take_loops_reset()) {
      output.reset_loops();
    }
    if (machine.take_shaper_reset()) {
      output.reset_shaper();
    }
    const Guidance guidance = machine.guidance(now, dt_s);
    output.produce(guidance,
                   {.pose_fresh = monitors.pose_fresh(),
                    .pose_stamp_ns = pose_stamp_ns,
                    .position_m = position_m,
                    .q_world_body = q_world_body,
                    .yaw_rad = yaw_rad,
                    .velocity_mps = velocity_filter.value()},
                   {.use = monitors.vision_fresh() && !now.vision_lost,
                    .features = vision.features,
                    .inlier_count = vision.inlier_count},
                   dt_s, out.setpoint, out.telemetry);
    thrust_low = params.output_mode != OutputMode::kRpyt ||
                 out.setpoint.kind != SetpointKind::kRpyt ||
                 out.setpoint.thrust < kLowThrustFraction * params.vehicle.hover_thrust;
    out.state = machine.state();
    out.sub_state = machine.sub_state();
    out.failsafes = monitors.bits();
  }
};

Expected<FlightController> FlightController::create(const ControlParams& params,
                                                    const pf::FieldParams& field,
                                                    const pf::ImageBodyMap& image_body) {
  if (auto ok = validate(params); !ok) {
    return Unexpected(ok.error());
  }
  const LambdaAdaptParams& a = params.shaping.lambda_adapt;
  if (a.enabled && !(field.lambda >= a.lambda_min && field.lambda <= a.lambda_max)) {
    return make_error("lambda_adapt: the field's lambda must lie in [lambda_min, lambda_max]",
                      "lambda_adapt.lambda_min");
  }
  auto shaper = CommandShaper::create(params.shaping, field, image_body);
  if (!shaper) {
    return Unexpected(shaper.error());
  }
  return FlightController(std::make_unique<Impl>(params, std::move(*shaper)));
}

FlightController::FlightController(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FlightController::FlightController(FlightController&&) noexcept = default;
FlightController& FlightController::operator=(FlightController&&) noexcept = default;
FlightController::~FlightController() = default;

StepOutput FlightController::step(std::int64_t t_ns, const PoseInput& pose,
                                  const VisionInput& vision, const Command& command,
                                  const VehicleInput& vehicle) {
  impl_->step(t_ns, pose, vision, command, vehicle);
  return impl_->out;
}

Expected<void> FlightController::retune(const GoalParams& goal, const pf::FieldParams& field) {
  ControlParams next = impl_->params;
  next.goal = goal;
  if (auto ok = validate(next); !ok) {
    return ok;
  }
  const LambdaAdaptParams& a = next.shaping.lambda_adapt;
  if (a.enabled && !(field.lambda >= a.lambda_min && field.lambda <= a.lambda_max)) {
    return make_error("lambda_adapt: the field's lambda must lie in [lambda_min, lambda_max]",
                      "lambda_adapt.lambda_min");
  }
  if (auto ok = impl_->output.retune(goal, field); !ok) {
    return ok;
  }
  impl_->machine.set_goal(goal);
  impl_->params.goal = goal;
  return {};
}

const pf::FieldParams& FlightController::field() const {
  return impl_->output.field();
}

FlightState FlightController::state() const {
  return impl_->machine.state();
}

FlightSubState FlightController::sub_state() const {
  return impl_->machine.sub_state();
}

const ControlParams& FlightController::params() const {
  return impl_->params;
}

}  // namespace fbpf::core::control
