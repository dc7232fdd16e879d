#include "core/control/flight_controller.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/control/command_shaper.hpp"
#include "core/control/goal_controller.hpp"
#include "core/control/hysteresis.hpp"
#include "core/control/inner_loops.hpp"

namespace fbpf::core::control {

namespace {

double seconds(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-9;
}

double yaw_of(const Eigen::Quaterniond& q) {
  // Heading of the body x axis in the world's horizontal plane (ZYX yaw).
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                    1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

bool finite(const Vec3& v) {
  return v.allFinite();
}

Vec2 xy(const Vec3& v) {
  return v.head<2>();
}

// Moves `value` towards `target` by at most `step`.
double approach(double value, double target, double step) {
  return value + std::clamp(target - value, -step, step);
}

}  // namespace

struct FlightController::Impl {
  Impl(const ControlParams& p, CommandShaper s)
      : params(p),
        shaper(std::move(s)),
        loops(p),
        velocity_filter(p.shaping.velocity_cutoff_hz, Vec3::Zero()),
        pose_monitor(0, p.failsafe.pose_recover_ns),
        vision_monitor(p.failsafe.vision_lost_ns, p.failsafe.vision_recover_ns),
        geofence_monitor(0, 0) {}

  ControlParams params;
  CommandShaper shaper;
  InnerLoops loops;

  // Clock.
  bool started = false;
  std::int64_t t_last_ns = 0;
  std::int64_t t_ns = 0;
  double dt_s = 0.0;

  // Pose.
  bool has_pose = false;
  std::int64_t pose_stamp_ns = 0;
  Vec3 position_m = Vec3::Zero();
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();
  double yaw_rad = 0.0;
  LowPass<Vec3> velocity_filter;
  bool pose_fresh = false;

  // Vision.
  bool has_vision = false;
  std::int64_t vision_stamp_ns = 0;
  bool vision_fresh = false;

  Hysteresis pose_monitor;
  Hysteresis vision_monitor;
  Hysteresis geofence_monitor;

  // State machine.
  FlightState state = FlightState::kIdle;
  std::int64_t state_since_ns = 0;
  double ground_z_m = 0.0;
  bool takeoff_pending = false;
  double takeoff_height_m = 0.0;  // above ground
  Vec3 hold_m = Vec3::Zero();     // position target of hover / take-off / landing
  double z_sp_m = 0.0;            // ramped altitude setpoint
  double vz_sp_mps = 0.0;         // its rate
  double yaw_sp_rad = 0.0;
  Vec2 goal_xy_m = Vec2::Zero();
  double goal_z_m = 0.0;
  // Vision hold (VisionLossAction::kHold) while navigating.
  bool vision_holding = false;
  std::int64_t vision_hold_since_ns = 0;
  Vec3 vision_hold_m = Vec3::Zero();
  // Geofence sequence: hover until geofence_land_ns, then land.
  bool geofence_sequence = false;
  std::int64_t geofence_land_ns = 0;
  // Controlled descent without pose.
  bool blind = false;
  std::int64_t blind_since_ns = 0;
  double blind_accel_s = 0.0;  // duration of the accelerating phase
  double blind_total_s = 0.0;  // then motors off
  double blind_hover_thrust = 0.0;

  StepOutput out;

  // ---- helpers ----------------------------------------------------------------------------
  void push(const Event& e) {
    Event copy = e;
    copy.t_ns = t_ns;
    out.events.push(copy);
  }

  void change_state(FlightState to, Reason reason) {
    if (to == state) {
      return;
    }
    push({.kind = EventKind::kStateChanged, .reason = reason, .from = state, .to = to});
    state = to;
    state_since_ns = t_ns;
  }

  void reject(const Command& c, Reason reason) {
    push({.kind = EventKind::kCommandRejected,
          .reason = reason,
          .from = state,
          .to = state,
          .command = c.kind,
          .command_id = c.id});
  }

  void accept(const Command& c) {
    push({.kind = EventKind::kCommandAccepted,
          .reason = Reason::kCommand,
          .from = state,
          .to = state,
          .command = c.kind,
          .command_id = c.id});
  }

  [[nodiscard]] bool inside_fence(const Vec3& p, double shrink_m) const {
    const GeofenceParams& g = params.geofence;
    return p.x() >= g.x_min_m + shrink_m && p.x() <= g.x_max_m - shrink_m &&
           p.y() >= g.y_min_m + shrink_m && p.y() <= g.y_max_m - shrink_m &&
           p.z() <= g.z_max_m - shrink_m;
  }

  // The point inside the fence, twice its margin in (so that holding it clears the breach).
  [[nodiscard]] Vec3 clamp_to_fence(const Vec3& p) const {
    const GeofenceParams& g = params.geofence;
    const double m = 2.0 * g.margin_m;
    return {std::clamp(p.x(), g.x_min_m + m, g.x_max_m - m),
            std::clamp(p.y(), g.y_min_m + m, g.y_max_m - m), std::min(p.z(), g.z_max_m - m)};
  }

  // Height (world z) is acceptable for a take-off target or a goal.
  [[nodiscard]] bool height_ok(double z_m, double ground_m) const {
    if (!std::isfinite(z_m) || z_m < ground_m + params.flight.min_height_m) {
      return false;
    }
    return !params.geofence.enabled || z_m <= params.geofence.z_max_m - params.geofence.margin_m;
  }

  void hold_here() {
    hold_m = position_m;
    z_sp_m = position_m.z();
    vz_sp_mps = 0.0;
  }

  void start_takeoff() {
    loops.reset();
    takeoff_pending = false;
    hold_m = Vec3(position_m.x(), position_m.y(), ground_z_m + takeoff_height_m);
    z_sp_m = position_m.z();
    yaw_sp_rad = yaw_rad;
    change_state(FlightState::kTakingOff, Reason::kCommand);
  }

  void start_blind_descent() {
    const FailsafeParams& f = params.failsafe;
    blind = true;
    blind_since_ns = t_ns;
    blind_hover_thrust = loops.hover_thrust();
    const double h = std::max(0.0, position_m.z() - ground_z_m - params.flight.touchdown_height_m);
    const double v = f.blind_descent_speed_mps;
    const double a = f.blind_descent_accel_mps2;
    if (h <= v * v / a) {
      // Too low to reach the descent speed: accelerate for half the height, no cruise phase
      // (the ground ends it).
      blind_accel_s = std::sqrt(h / a);
      blind_total_s = 2.0 * blind_accel_s;
    } else {
      blind_accel_s = v / a;
      blind_total_s = blind_accel_s + (h - 0.5 * a * blind_accel_s * blind_accel_s) / v;
    }
  }

  // ---- inputs -----------------------------------------------------------------------------
  void ingest_pose(const PoseInput& pose) {
    if (!pose.valid || (has_pose && pose.stamp_ns == pose_stamp_ns)) {
      return;  // nothing new
    }
    if (has_pose && pose.stamp_ns < pose_stamp_ns) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kTimeWentBack});
      return;
    }
    const Eigen::Vector4d q = pose.q_world_body.coeffs();
    if (!finite(pose.position_m) || !q.allFinite() || q.norm() < 0.5 ||
        (pose.has_velocity && !finite(pose.velocity_mps))) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kNonFinite});
      return;
    }
    if (pose.has_velocity) {
      velocity_filter.reset(pose.velocity_mps);
    } else if (has_pose) {
      const double dt = seconds(pose.stamp_ns - pose_stamp_ns);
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

  void ingest_vision(const VisionInput& vision) {
    if (!vision.valid || (has_vision && vision.stamp_ns == vision_stamp_ns)) {
      return;
    }
    if (has_vision && vision.stamp_ns < vision_stamp_ns) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kTimeWentBack});
      return;
    }
    has_vision = true;
    vision_stamp_ns = vision.stamp_ns;
  }

  void monitor(const VisionInput& vision) {
    const FailsafeParams& f = params.failsafe;
    pose_fresh = has_pose && t_ns - pose_stamp_ns <= f.pose_stale_ns;
    const Transition pose_t = pose_monitor.update(t_ns, !pose_fresh, pose_fresh, true);
    if (pose_t == Transition::kRaised) {
      push({.kind = EventKind::kFailsafeRaised,
            .reason = Reason::kPoseStale,
            .failsafe = Failsafe::kPoseStale});
    } else if (pose_t == Transition::kCleared) {
      push({.kind = EventKind::kFailsafeCleared,
            .reason = Reason::kPoseRecovered,
            .failsafe = Failsafe::kPoseStale});
    }

    vision_fresh = has_vision && t_ns - vision_stamp_ns <= f.vision_stale_ns;
    const auto inliers = static_cast<std::int64_t>(vision.inlier_count);
    const bool low = vision_fresh && inliers < f.lost_inliers;
    const bool good = vision_fresh && inliers >= f.recover_inliers;
    const Transition vision_t =
        vision_monitor.update(t_ns, !vision_fresh || low, good, !vision_fresh);
    if (vision_t == Transition::kRaised) {
      push({.kind = EventKind::kFailsafeRaised,
            .reason = vision_fresh ? Reason::kVisionInliersLow : Reason::kVisionStale,
            .failsafe = Failsafe::kVisionLost});
    } else if (vision_t == Transition::kCleared) {
      push({.kind = EventKind::kFailsafeCleared, .failsafe = Failsafe::kVisionLost});
    }

    if (params.geofence.enabled && pose_fresh) {
      const bool outside = !inside_fence(position_m, 0.0);
      const bool well_inside = inside_fence(position_m, params.geofence.margin_m);
      const Transition fence_t = geofence_monitor.update(t_ns, outside, well_inside);
      if (fence_t == Transition::kRaised) {
        push({.kind = EventKind::kFailsafeRaised,
              .reason = Reason::kGeofenceBreach,
              .failsafe = Failsafe::kGeofence});
      } else if (fence_t == Transition::kCleared) {
        push({.kind = EventKind::kFailsafeCleared, .failsafe = Failsafe::kGeofence});
      }
    }
  }

  // ---- commands ---------------------------------------------------------------------------
  void handle(const Command& c) {
    switch (c.kind) {
      case CommandKind::kNone:
        return;
      case CommandKind::kStop:
        accept(c);
        blind = false;
        change_state(FlightState::kEmergency, Reason::kCommand);
        return;
      case CommandKind::kReset:
        if (state != FlightState::kEmergency) {
          return reject(c, Reason::kNotInThisState);
        }
        accept(c);
        change_state(FlightState::kIdle, Reason::kCommand);
        return;
      case CommandKind::kArm:
        if (state != FlightState::kIdle) {
          return reject(c, Reason::kNotInThisState);
        }
        if (!pose_fresh) {
          return reject(c, Reason::kPoseStale);
        }
        accept(c);
        arm();
        return;
      case CommandKind::kDisarm:
        if (state != FlightState::kArmed) {
          return reject(c, Reason::kNotInThisState);
        }
        accept(c);
        takeoff_pending = false;
        change_state(FlightState::kIdle, Reason::kCommand);
        return;
      case CommandKind::kTakeOff:
        return handle_takeoff(c);
      case CommandKind::kGoTo:
        return handle_goto(c);
      case CommandKind::kHold:
        if (state == FlightState::kHovering) {
          return accept(c);  // already holding
        }
        if (state != FlightState::kTakingOff && state != FlightState::kNavigating) {
          return reject(c, Reason::kNotInThisState);
        }
        if (!pose_fresh) {
          return reject(c, Reason::kPoseStale);
        }
        accept(c);
        hold_here();
        change_state(FlightState::kHovering, Reason::kCommand);
        return;
      case CommandKind::kLand:
        if (state == FlightState::kLanding) {
          return accept(c);  // already landing
        }
        if (!airborne(state)) {
          return reject(c, Reason::kNotInThisState);
        }
        accept(c);
        start_landing(Reason::kCommand);
        return;
    }
  }

  void arm() {
    ground_z_m = position_m.z();
    takeoff_pending = false;
    change_state(FlightState::kArmed, Reason::kCommand);
  }

  void handle_takeoff(const Command& c) {
    if (state != FlightState::kIdle && state != FlightState::kArmed) {
      return reject(c, Reason::kNotInThisState);
    }
    if (!pose_fresh) {
      return reject(c, Reason::kPoseStale);
    }
    const double height = std::isnan(c.height_m) ? params.flight.takeoff_height_m : c.height_m;
    const double ground = state == FlightState::kIdle ? position_m.z() : ground_z_m;
    if (!height_ok(ground + height, ground)) {
      return reject(c, Reason::kHeightOutOfRange);
    }
    accept(c);
    if (state == FlightState::kIdle) {
      arm();
    }
    takeoff_height_m = height;
    takeoff_pending = true;
    if (t_ns - state_since_ns >= params.flight.unlock_ns) {
      start_takeoff();
    }
  }

  void handle_goto(const Command& c) {
    if (state != FlightState::kHovering && state != FlightState::kNavigating) {
      return reject(c, Reason::kNotInThisState);
    }
    if (!pose_fresh) {
      return reject(c, Reason::kPoseStale);
    }
    if (!c.goal_xy_m.allFinite() || std::isinf(c.z_m)) {
      return reject(c, Reason::kGoalNotFinite);
    }
    if (geofence_sequence) {
      return reject(c, Reason::kGeofenceBreach);
    }
    const double z = std::isnan(c.z_m) ? z_sp_m : c.z_m;
    if (!height_ok(z, ground_z_m)) {
      return reject(c, Reason::kHeightOutOfRange);
    }
    if (params.geofence.enabled &&
        !inside_fence(Vec3(c.goal_xy_m.x(), c.goal_xy_m.y(), z), params.geofence.margin_m)) {
      return reject(c, Reason::kGoalOutsideGeofence);
    }
    accept(c);
    goal_xy_m = c.goal_xy_m;
    goal_z_m = z;
    vision_holding = false;
    shaper.reset();
    change_state(FlightState::kNavigating, Reason::kCommand);
  }

  void start_landing(Reason reason) {
    hold_m = Vec3(position_m.x(), position_m.y(), ground_z_m);
    if (state != FlightState::kLanding) {
      z_sp_m = std::min(z_sp_m, position_m.z());
    }
    change_state(FlightState::kLanding, reason);
  }

  // ---- conditions -------------------------------------------------------------------------
  void conditions() {
    const FlightParams& f = params.flight;
    // Pose failsafe first: it decides whether anything below can use the pose.
    if (pose_monitor.active() && airborne(state) && !blind) {
      start_blind_descent();
      if (state != FlightState::kLanding) {
        change_state(FlightState::kLanding, Reason::kPoseLost);
      }
    }
    if (blind) {
      if (state != FlightState::kLanding) {
        blind = false;  // left by a command (Stop)
      } else if (!pose_monitor.active()) {
        blind = false;
        hold_here();
        change_state(FlightState::kHovering, Reason::kPoseRecovered);
      } else if (t_ns - blind_since_ns >= static_cast<std::int64_t>(blind_total_s * 1e9)) {
        blind = false;
        change_state(FlightState::kIdle, Reason::kBlindDescentDone);
      }
      return;
    }
    // Geofence: hover inside the fence, then land.
    if (geofence_monitor.active() && !geofence_sequence &&
        (state == FlightState::kTakingOff || state == FlightState::kHovering ||
         state == FlightState::kNavigating)) {
      geofence_sequence = true;
      geofence_land_ns = t_ns + params.geofence.hover_ns;
      hold_m = clamp_to_fence(position_m);
      z_sp_m = std::min(z_sp_m, hold_m.z());
      change_state(FlightState::kHovering, Reason::kGeofenceBreach);
    }
    if (geofence_sequence) {
      if (!airborne(state)) {
        geofence_sequence = false;
      } else if (state == FlightState::kHovering && t_ns >= geofence_land_ns) {
        start_landing(Reason::kGeofenceLand);
      }
    }

    switch (state) {
      case FlightState::kArmed:
        if (takeoff_pending && pose_fresh && t_ns - state_since_ns >= f.unlock_ns) {
          start_takeoff();
        } else if (t_ns - state_since_ns >= f.arm_timeout_ns) {
          takeoff_pending = false;
          change_state(FlightState::kIdle, Reason::kArmTimeout);
        }
        break;
      case FlightState::kTakingOff:
        if (z_sp_m >= hold_m.z() &&
            std::abs(position_m.z() - hold_m.z()) <= f.takeoff_tolerance_m) {
          change_state(FlightState::kHovering, Reason::kTakeoffComplete);
        } else if (t_ns - state_since_ns >= f.takeoff_timeout_ns) {
          start_landing(Reason::kTakeoffTimeout);
        }
        break;
      case FlightState::kNavigating:
        navigation_conditions();
        break;
      case FlightState::kLanding:
        if (position_m.z() <= ground_z_m + f.touchdown_height_m) {
          change_state(FlightState::kIdle, Reason::kTouchdown);
        }
        break;
      default:
        break;
    }
  }

  void navigation_conditions() {
    const FailsafeParams& f = params.failsafe;
    const GoalVelocity g = goal_velocity(params.goal, xy(position_m), goal_xy_m);
    if (g.reached) {
      push({.kind = EventKind::kGoalReached, .reason = Reason::kGoalReached});
      hold_m = Vec3(goal_xy_m.x(), goal_xy_m.y(), goal_z_m);
      vision_holding = false;
      change_state(FlightState::kHovering, Reason::kGoalReached);
      return;
    }
    if (f.vision_action != VisionLossAction::kHold) {
      return;
    }
    if (vision_monitor.active() && !vision_holding) {
      vision_holding = true;
      vision_hold_since_ns = t_ns;
      vision_hold_m = position_m;
    } else if (!vision_monitor.active() && vision_holding) {
      vision_holding = false;
      shaper.reset();
    }
    if (vision_holding && f.vision_hold_timeout_ns > 0 &&
        t_ns - vision_hold_since_ns >= f.vision_hold_timeout_ns) {
      vision_holding = false;
      start_landing(Reason::kVisionHoldTimeout);
    }
  }

  // ---- outputs ----------------------------------------------------------------------------
  [[nodiscard]] Vec2 hold_velocity(const Vec3& target) const {
    Vec2 v = params.position.kp_per_s * (xy(target) - xy(position_m));
    const double n = v.norm();
    if (n > params.position.max_speed_mps) {
      v *= params.position.max_speed_mps / n;
    }
    return v;
  }

  // Ramps the altitude setpoint towards `target` at `speed` and records the ramp's rate.
  void ramp_z(double target, double speed) {
    const double before = z_sp_m;
    z_sp_m = approach(z_sp_m, target, speed * dt_s);
    vz_sp_mps = dt_s > 0.0 ? (z_sp_m - before) / dt_s : 0.0;
  }

  void fill_pose(Setpoint& sp) const {
    sp.pose.valid = pose_fresh;
    sp.pose.stamp_ns = pose_stamp_ns;
    sp.pose.position_m = position_m;
    sp.pose.q_world_body = q_world_body;
  }

  void motors_off(Setpoint& sp) const {
    sp.kind = params.output_mode == OutputMode::kRpyt ? SetpointKind::kRpyt : SetpointKind::kStop;
    sp.attitude = AttitudeCommand{};
    sp.thrust = 0;
  }

  void blind_output(Setpoint& sp, Telemetry& tm) const {
    const double since = seconds(t_ns - blind_since_ns);
    const FailsafeParams& f = params.failsafe;
    if (params.output_mode == OutputMode::kVelocityWorld) {
      sp.kind = SetpointKind::kVelocityWorld;
      sp.velocity = VelocityCommand{};
      const double v =
          since < blind_accel_s ? f.blind_descent_accel_mps2 * since : f.blind_descent_speed_mps;
      sp.velocity.vz_mps = -v;
      tm.velocity_sp_mps = Vec3(0.0, 0.0, -v);
      return;
    }
    // Level attitude; thrust for −a while accelerating, then the hover estimate (constant
    // descent speed); the controller turns the motors off after blind_total_s.
    const double az = since < blind_accel_s ? -f.blind_descent_accel_mps2 : 0.0;
    const double thrust = std::clamp(blind_hover_thrust * (1.0 + az / kGravityMps2),
                                     params.vehicle.thrust_min, params.vehicle.thrust_max);
    sp.kind = SetpointKind::kRpyt;
    sp.attitude = AttitudeCommand{};
    sp.thrust = static_cast<std::uint16_t>(std::lround(thrust));
    tm.acceleration_sp_mps2 = Vec3(0.0, 0.0, az);
  }

  void flying_output(const VisionInput& vision, Setpoint& sp, Telemetry& tm) {
    const FlightParams& f = params.flight;
    Vec2 v_sp = Vec2::Zero();
    switch (state) {
      case FlightState::kTakingOff:
        ramp_z(hold_m.z(), f.climb_speed_mps);
        v_sp = hold_velocity(hold_m);
        break;
      case FlightState::kLanding:
        ramp_z(ground_z_m, f.descent_speed_mps);
        v_sp = hold_velocity(hold_m);
        break;
      case FlightState::kNavigating:
        ramp_z(goal_z_m, f.climb_speed_mps);
        v_sp = vision_holding ? hold_velocity(vision_hold_m) : navigate(vision, tm);
        break;
      default:  // Hovering
        ramp_z(hold_m.z(), f.climb_speed_mps);
        v_sp = hold_velocity(hold_m);
        break;
    }
    tm.position_sp_m = Vec3(hold_m.x(), hold_m.y(), z_sp_m);
    if (state == FlightState::kNavigating) {
      tm.position_sp_m.head<2>() = vision_holding ? xy(vision_hold_m) : goal_xy_m;
    }
    const Vec3 velocity = velocity_filter.value();
    if (params.output_mode == OutputMode::kVelocityWorld) {
      // The onboard controller tracks velocity; altitude by the cascade's P law on the ramp.
      const double vz = std::clamp(vz_sp_mps + params.altitude.kp_per_s * (z_sp_m - position_m.z()),
                                   -params.altitude.max_speed_mps, params.altitude.max_speed_mps);
      sp.kind = SetpointKind::kVelocityWorld;
      sp.velocity.vx_mps = v_sp.x();
      sp.velocity.vy_mps = v_sp.y();
      sp.velocity.vz_mps = vz;
      sp.velocity.yaw_rate_rad_s = yaw_hold_rate(params.vehicle, yaw_sp_rad, yaw_rad);
      tm.velocity_sp_mps = Vec3(v_sp.x(), v_sp.y(), vz);
      return;
    }
    const InnerLoopOutput loop = loops.update({.velocity_sp_mps = v_sp,
                                               .z_sp_m = z_sp_m,
                                               .vz_sp_mps = vz_sp_mps,
                                               .velocity_mps = velocity,
                                               .z_m = position_m.z(),
                                               .yaw_rad = yaw_rad,
                                               .yaw_sp_rad = yaw_sp_rad,
                                               .dt_s = dt_s});
    sp.kind = SetpointKind::kRpyt;
    sp.attitude = loop.attitude;
    sp.thrust = loop.thrust;
    tm.velocity_sp_mps = Vec3(v_sp.x(), v_sp.y(), vz_sp_mps);
    tm.acceleration_sp_mps2 = loop.acceleration_sp_mps2;
  }

  Vec2 navigate(const VisionInput& vision, Telemetry& tm) {
    const GoalVelocity g = goal_velocity(params.goal, xy(position_m), goal_xy_m);
    const bool use_vision = vision_fresh && !vision_monitor.active();
    const ShapedCommand shaped =
        shaper.shape({.goal_velocity_mps = g.v_mps,
                      .yaw_rad = yaw_rad,
                      .features = use_vision ? vision.features : std::span<const pf::Feature>{},
                      .inlier_count = vision.inlier_count,
                      .goal_only = !use_vision,
                      .velocity_mps = xy(velocity_filter.value()),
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

  void output(const VisionInput& vision) {
    Setpoint& sp = out.setpoint;
    Telemetry& tm = out.telemetry;
    tm.dt_s = dt_s;
    tm.position_m = position_m;
    tm.velocity_mps = velocity_filter.value();
    tm.yaw_rad = yaw_rad;
    tm.lambda = shaper.lambda();
    fill_pose(sp);
    if (!airborne(state)) {
      motors_off(sp);
      z_sp_m = position_m.z();
      vz_sp_mps = 0.0;
    } else if (blind) {
      blind_output(sp, tm);
    } else {
      flying_output(vision, sp, tm);
    }
    tm.hover_thrust = loops.hover_thrust();
    out.state = state;
    out.failsafes = (pose_monitor.active() ? failsafe_bit(Failsafe::kPoseStale) : 0U) |
                    (vision_monitor.active() ? failsafe_bit(Failsafe::kVisionLost) : 0U) |
                    (geofence_monitor.active() ? failsafe_bit(Failsafe::kGeofence) : 0U);
  }

  void step(std::int64_t now_ns, const PoseInput& pose, const VisionInput& vision,
            const Command& command) {
    out.events.clear();
    out.setpoint = Setpoint{};
    out.telemetry = Telemetry{};
    t_ns = now_ns;
    dt_s = 0.0;
    if (!started) {
      started = true;
      state_since_ns = now_ns;
    } else if (now_ns < t_last_ns) {
      push({.kind = EventKind::kInputRejected, .reason = Reason::kTimeWentBack});
      t_ns = t_last_ns;  // time never runs backwards inside the controller
    } else {
      const std::int64_t gap = now_ns - t_last_ns;
      if (gap > params.failsafe.max_step_gap_ns) {
        push({.kind = EventKind::kStepGap});
      }
      dt_s = seconds(std::min(gap, params.failsafe.max_step_gap_ns));
    }
    t_last_ns = t_ns;
    ingest_pose(pose);
    ingest_vision(vision);
    monitor(vision);
    handle(command);
    conditions();
    output(vision);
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
                                  const VisionInput& vision, const Command& command) {
  impl_->step(t_ns, pose, vision, command);
  return impl_->out;
}

FlightState FlightController::state() const {
  return impl_->state;
}

const ControlParams& FlightController::params() const {
  return impl_->params;
}

}  // namespace fbpf::core::control
