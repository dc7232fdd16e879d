#include "core/control/flight_state_machine.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/control/failsafe_monitors.hpp"
#include "core/control/flight_controller.hpp"
#include "core/control/goal_controller.hpp"

namespace fbpf::core::control {

namespace {

// Moves `value` towards `target` by at most `step`.
double approach(double value, double target, double step) {
  return value + std::clamp(target - value, -step, step);
}

}  // namespace

FlightStateMachine::FlightStateMachine(const ControlParams& params) : params_(params) {}

void FlightStateMachine::start(std::int64_t t_ns) {
  state_since_ns_ = t_ns;
}

FlightSubState FlightStateMachine::sub_state() const {
  switch (state_) {
    case FlightState::kArmed:
      return takeoff_pending_ ? FlightSubState::kTakeOffPending : FlightSubState::kNone;
    case FlightState::kHovering:
      return geofence_.active ? FlightSubState::kGeofenceHold : FlightSubState::kNone;
    case FlightState::kNavigating:
      return vision_hold_.active ? FlightSubState::kVisionHold : FlightSubState::kNone;
    case FlightState::kLanding:
      if (blind_.active) {
        return FlightSubState::kBlindDescent;
      }
      return geofence_.active ? FlightSubState::kGeofenceLanding : failsafe_landing_;
    default:
      return FlightSubState::kNone;
  }
}

// ---- helpers ------------------------------------------------------------------------------
void FlightStateMachine::push(const Event& e) {
  Event copy = e;
  copy.t_ns = t_ns_;
  events_->push(copy);
}

void FlightStateMachine::change_state(FlightState to, Reason reason) {
  if (to == state_) {
    return;
  }
  push({.kind = EventKind::kStateChanged, .reason = reason, .from = state_, .to = to});
  state_ = to;
  state_since_ns_ = t_ns_;
}

void FlightStateMachine::reject(const Command& c, Reason reason) {
  push({.kind = EventKind::kCommandRejected,
        .reason = reason,
        .from = state_,
        .to = state_,
        .command = c.kind,
        .command_id = c.id});
}

void FlightStateMachine::accept(const Command& c) {
  push({.kind = EventKind::kCommandAccepted,
        .reason = Reason::kCommand,
        .from = state_,
        .to = state_,
        .command = c.kind,
        .command_id = c.id});
}

// Height (world z) is acceptable for a take-off target or a goal.
bool FlightStateMachine::height_ok(double z_m, double ground_m) const {
  if (!std::isfinite(z_m) || z_m < ground_m + params_.flight.min_height_m) {
    return false;
  }
  return !params_.geofence.enabled || z_m <= params_.geofence.z_max_m - params_.geofence.margin_m;
}

void FlightStateMachine::hold_here() {
  hold_m_ = now_->position_m;
  z_sp_m_ = now_->position_m.z();
  vz_sp_mps_ = 0.0;
}

void FlightStateMachine::arm() {
  ground_z_m_ = now_->position_m.z();
  takeoff_pending_ = false;
  change_state(FlightState::kArmed, Reason::kCommand);
}

void FlightStateMachine::start_takeoff() {
  loops_reset_ = true;
  takeoff_pending_ = false;
  const Eigen::Vector3d& p = now_->position_m;
  hold_m_ = Eigen::Vector3d(p.x(), p.y(), ground_z_m_ + takeoff_height_m_);
  z_sp_m_ = p.z();
  yaw_sp_rad_ = now_->yaw_rad;
  change_state(FlightState::kTakingOff, Reason::kCommand);
}

void FlightStateMachine::start_landing(Reason reason) {
  failsafe_landing_ = reason == Reason::kBatteryLow ? FlightSubState::kBatteryLanding
                      : reason == Reason::kLinkLost ? FlightSubState::kLinkLostLanding
                                                    : FlightSubState::kNone;
  const Eigen::Vector3d& p = now_->position_m;
  hold_m_ = Eigen::Vector3d(p.x(), p.y(), ground_z_m_);
  if (state_ != FlightState::kLanding) {
    z_sp_m_ = std::min(z_sp_m_, p.z());
  }
  change_state(FlightState::kLanding, reason);
}

void FlightStateMachine::start_blind_descent() {
  const FailsafeParams& f = params_.failsafe;
  blind_.active = true;
  blind_.since_ns = t_ns_;
  const double h =
      std::max(0.0, now_->position_m.z() - ground_z_m_ - params_.flight.touchdown_height_m);
  const double v = f.blind_descent_speed_mps;
  const double a = f.blind_descent_accel_mps2;
  if (h <= v * v / a) {
    // Too low to reach the descent speed: accelerate for half the height, no cruise phase
    // (the ground ends it).
    blind_.accel_s = std::sqrt(h / a);
    blind_.total_s = 2.0 * blind_.accel_s;
  } else {
    blind_.accel_s = v / a;
    blind_.total_s = blind_.accel_s + (h - 0.5 * a * blind_.accel_s * blind_.accel_s) / v;
  }
}

// ---- one step -----------------------------------------------------------------------------
void FlightStateMachine::step(const Command& command, const Situation& now, EventList& events) {
  now_ = &now;
  events_ = &events;
  t_ns_ = now.t_ns;
  handle(command);
  conditions();
  now_ = nullptr;
  events_ = nullptr;
}

// ---- commands -----------------------------------------------------------------------------
void FlightStateMachine::handle(const Command& c) {
  const bool pose_fresh = now_->pose_fresh;
  switch (c.kind) {
    case CommandKind::kNone:
      return;
    case CommandKind::kStop:
      accept(c);
      blind_.active = false;
      change_state(FlightState::kEmergency, Reason::kCommand);
      return;
    case CommandKind::kReset:
      if (state_ != FlightState::kEmergency) {
        return reject(c, Reason::kNotInThisState);
      }
      accept(c);
      change_state(FlightState::kIdle, Reason::kCommand);
      return;
    case CommandKind::kArm:
      if (state_ != FlightState::kIdle) {
        return reject(c, Reason::kNotInThisState);
      }
      if (!pose_fresh) {
        return reject(c, Reason::kPoseStale);
      }
      accept(c);
      arm();
      return;
    case CommandKind::kDisarm:
      if (state_ != FlightState::kArmed) {
        return reject(c, Reason::kNotInThisState);
      }
      accept(c);
      takeoff_pending_ = false;
      change_state(FlightState::kIdle, Reason::kCommand);
      return;
    case CommandKind::kTakeOff:
      return handle_takeoff(c);
    case CommandKind::kGoTo:
      return handle_goto(c);
    case CommandKind::kHold:
      if (state_ == FlightState::kHovering) {
        return accept(c);  // already holding
      }
      if (state_ != FlightState::kTakingOff && state_ != FlightState::kNavigating) {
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
      if (state_ == FlightState::kLanding) {
        return accept(c);  // already landing
      }
      if (!airborne(state_)) {
        return reject(c, Reason::kNotInThisState);
      }
      accept(c);
      start_landing(Reason::kCommand);
      return;
  }
}

void FlightStateMachine::handle_takeoff(const Command& c) {
  if (state_ != FlightState::kIdle && state_ != FlightState::kArmed) {
    return reject(c, Reason::kNotInThisState);
  }
  if (!now_->pose_fresh) {
    return reject(c, Reason::kPoseStale);
  }
  if (now_->battery_low) {
    return reject(c, Reason::kBatteryLow);
  }
  if (now_->battery_below_takeoff) {
    return reject(c, Reason::kBatteryBelowTakeoff);
  }
  const double height = std::isnan(c.height_m) ? params_.flight.takeoff_height_m : c.height_m;
  const double ground = state_ == FlightState::kIdle ? now_->position_m.z() : ground_z_m_;
  if (!height_ok(ground + height, ground)) {
    return reject(c, Reason::kHeightOutOfRange);
  }
  accept(c);
  if (state_ == FlightState::kIdle) {
    arm();
  }
  takeoff_height_m_ = height;
  takeoff_pending_ = true;
  if (t_ns_ - state_since_ns_ >= params_.flight.unlock_ns) {
    start_takeoff();
  }
}

void FlightStateMachine::handle_goto(const Command& c) {
  if (state_ != FlightState::kHovering && state_ != FlightState::kNavigating) {
    return reject(c, Reason::kNotInThisState);
  }
  if (!now_->pose_fresh) {
    return reject(c, Reason::kPoseStale);
  }
  if (!c.goal_xy_m.allFinite() || std::isinf(c.z_m)) {
    return reject(c, Reason::kGoalNotFinite);
  }
  if (geofence_.active) {
    return reject(c, Reason::kGeofenceBreach);
  }
  const double z = std::isnan(c.z_m) ? z_sp_m_ : c.z_m;
  if (!height_ok(z, ground_z_m_)) {
    return reject(c, Reason::kHeightOutOfRange);
  }
  if (params_.geofence.enabled &&
      !inside_fence(params_.geofence, Eigen::Vector3d(c.goal_xy_m.x(), c.goal_xy_m.y(), z),
                    params_.geofence.margin_m)) {
    return reject(c, Reason::kGoalOutsideGeofence);
  }
  accept(c);
  goal_xy_m_ = c.goal_xy_m;
  goal_z_m_ = z;
  vision_hold_.active = false;
  shaper_reset_ = true;
  change_state(FlightState::kNavigating, Reason::kCommand);
}

// ---- conditions ---------------------------------------------------------------------------
void FlightStateMachine::conditions() {
  const FlightParams& f = params_.flight;
  const Eigen::Vector3d& position = now_->position_m;
  // Pose failsafe first: it decides whether anything below can use the pose.
  if (now_->pose_lost && airborne(state_) && !blind_.active) {
    start_blind_descent();
    blind_.was_landing = state_ == FlightState::kLanding;
    if (state_ != FlightState::kLanding) {
      change_state(FlightState::kLanding, Reason::kPoseLost);
    }
  }
  if (blind_.active) {
    if (state_ != FlightState::kLanding) {
      blind_.active = false;  // left by a command (Stop)
    } else if (!now_->pose_lost && blind_.was_landing) {
      // Pose back during a landing (the operator's, the geofence's, the battery's, the link's):
      // the landing goes on from where the vehicle is, as what it was.
      // (The pose failsafe's own cleared event says the pose is back; the state stays Landing.)
      blind_.active = false;
      hold_m_ = Eigen::Vector3d(position.x(), position.y(), ground_z_m_);
      z_sp_m_ = std::min(z_sp_m_, position.z());
    } else if (!now_->pose_lost) {
      blind_.active = false;
      hold_here();
      change_state(FlightState::kHovering, Reason::kPoseRecovered);
    } else if (t_ns_ - blind_.since_ns >= static_cast<std::int64_t>(blind_.total_s * 1e9)) {
      blind_.active = false;
      change_state(FlightState::kIdle, Reason::kBlindDescentDone);
    }
    return;
  }
  // Geofence: hover inside the fence, then land.
  if (now_->geofence_breach && !geofence_.active &&
      (state_ == FlightState::kTakingOff || state_ == FlightState::kHovering ||
       state_ == FlightState::kNavigating)) {
    geofence_.active = true;
    geofence_.land_ns = t_ns_ + params_.geofence.hover_ns;
    hold_m_ = clamp_to_fence(params_.geofence, position);
    z_sp_m_ = std::min(z_sp_m_, hold_m_.z());
    change_state(FlightState::kHovering, Reason::kGeofenceBreach);
  }
  if (geofence_.active) {
    if (!airborne(state_)) {
      geofence_.active = false;
    } else if (state_ == FlightState::kHovering && t_ns_ >= geofence_.land_ns) {
      start_landing(Reason::kGeofenceLand);
    }
  }
  // Battery low or link lost: land where the vehicle is (a landing under way goes on). A take-off
  // still waiting for its unlock is dropped with it (Armed is not airborne: the start is refused).
  if ((now_->battery_low || now_->link_lost) && airborne(state_) &&
      state_ != FlightState::kLanding) {
    geofence_.active = false;
    vision_hold_.active = false;
    start_landing(now_->battery_low ? Reason::kBatteryLow : Reason::kLinkLost);
  }
  if (now_->battery_low && state_ == FlightState::kArmed && takeoff_pending_) {
    takeoff_pending_ = false;
    change_state(FlightState::kIdle, Reason::kBatteryLow);
  }

  switch (state_) {
    case FlightState::kArmed:
      if (takeoff_pending_ && now_->pose_fresh && t_ns_ - state_since_ns_ >= f.unlock_ns) {
        start_takeoff();
      } else if (t_ns_ - state_since_ns_ >= f.arm_timeout_ns) {
        takeoff_pending_ = false;
        change_state(FlightState::kIdle, Reason::kArmTimeout);
      }
      break;
    case FlightState::kTakingOff:
      if (z_sp_m_ >= hold_m_.z() && std::abs(position.z() - hold_m_.z()) <= f.takeoff_tolerance_m) {
        change_state(FlightState::kHovering, Reason::kTakeoffComplete);
      } else if (t_ns_ - state_since_ns_ >= f.takeoff_timeout_ns) {
        start_landing(Reason::kTakeoffTimeout);
      }
      break;
    case FlightState::kNavigating:
      navigation_conditions();
      break;
    case FlightState::kLanding:
      landing_conditions(position);
      break;
    default:
      break;
  }
}

void FlightStateMachine::landing_conditions(const Eigen::Vector3d& position) {
  const FlightParams& f = params_.flight;
  if (position.z() <= ground_z_m_ + f.touchdown_height_m) {
    change_state(FlightState::kIdle, Reason::kTouchdown);
    return;
  }
  // Resting on something: the setpoint is down, the thrust is low, the height does not move.
  const bool resting_possible = !blind_.active && z_sp_m_ <= ground_z_m_ && now_->thrust_low;
  if (!resting_possible) {
    settle_.active = false;
  } else if (!settle_.active || std::abs(position.z() - settle_.z_m) > f.touchdown_height_m) {
    settle_ = Settle{.active = true, .since_ns = t_ns_, .z_m = position.z()};
  } else if (t_ns_ - settle_.since_ns >= f.touchdown_settle_ns) {
    settle_.active = false;
    change_state(FlightState::kIdle, Reason::kTouchdown);
    return;
  }
  if (t_ns_ - state_since_ns_ >= f.land_timeout_ns) {
    settle_.active = false;
    change_state(FlightState::kIdle, Reason::kLandTimeout);
  }
}

void FlightStateMachine::navigation_conditions() {
  const FailsafeParams& f = params_.failsafe;
  const GoalVelocity g = goal_velocity(params_.goal, now_->position_m.head<2>(), goal_xy_m_);
  if (g.reached) {
    push({.kind = EventKind::kGoalReached, .reason = Reason::kGoalReached});
    hold_m_ = Eigen::Vector3d(goal_xy_m_.x(), goal_xy_m_.y(), goal_z_m_);
    vision_hold_.active = false;
    change_state(FlightState::kHovering, Reason::kGoalReached);
    return;
  }
  if (f.vision_action != VisionLossAction::kHold) {
    return;
  }
  if (now_->vision_lost && !vision_hold_.active) {
    vision_hold_.active = true;
    vision_hold_.since_ns = t_ns_;
    vision_hold_.at_m = now_->position_m;
  } else if (!now_->vision_lost && vision_hold_.active) {
    vision_hold_.active = false;
    shaper_reset_ = true;
  }
  if (vision_hold_.active && f.vision_hold_timeout_ns > 0 &&
      t_ns_ - vision_hold_.since_ns >= f.vision_hold_timeout_ns) {
    vision_hold_.active = false;
    start_landing(Reason::kVisionHoldTimeout);
  }
}

// ---- what to fly --------------------------------------------------------------------------
void FlightStateMachine::ramp_z(double target, double speed, double dt_s) {
  const double before = z_sp_m_;
  z_sp_m_ = approach(z_sp_m_, target, speed * dt_s);
  vz_sp_mps_ = dt_s > 0.0 ? (z_sp_m_ - before) / dt_s : 0.0;
}

Guidance FlightStateMachine::guidance(const Situation& now, double dt_s) {
  Guidance g;
  if (!airborne(state_)) {
    z_sp_m_ = now.position_m.z();
    vz_sp_mps_ = 0.0;
    g.kind = GuidanceKind::kMotorsOff;
  } else if (blind_.active) {
    g.kind = GuidanceKind::kBlindDescent;
    g.blind_elapsed_s = step_seconds(now.t_ns - blind_.since_ns);
    g.blind_accel_s = blind_.accel_s;
  } else {
    const FlightParams& f = params_.flight;
    g.kind = GuidanceKind::kHold;
    g.target_xy_m = hold_m_.head<2>();
    switch (state_) {
      case FlightState::kTakingOff:
        ramp_z(hold_m_.z(), f.climb_speed_mps, dt_s);
        break;
      case FlightState::kLanding:
        ramp_z(ground_z_m_, f.descent_speed_mps, dt_s);
        break;
      case FlightState::kNavigating:
        ramp_z(goal_z_m_, f.climb_speed_mps, dt_s);
        if (vision_hold_.active) {
          g.target_xy_m = vision_hold_.at_m.head<2>();
        } else {
          g.kind = GuidanceKind::kNavigate;
          g.target_xy_m = goal_xy_m_;
        }
        break;
      default:  // Hovering
        ramp_z(hold_m_.z(), f.climb_speed_mps, dt_s);
        break;
    }
  }
  g.z_sp_m = z_sp_m_;
  g.vz_sp_mps = vz_sp_mps_;
  g.yaw_sp_rad = yaw_sp_rad_;
  return g;
}

}  // namespace fbpf::core::control
