#include "core/control/flight_state.hpp"

namespace fbpf::core::control {

const char* to_string(FlightState state) {
  switch (state) {
    case FlightState::kIdle:
      return "idle";
    case FlightState::kArmed:
      return "armed";
    case FlightState::kTakingOff:
      return "taking_off";
    case FlightState::kHovering:
      return "hovering";
    case FlightState::kNavigating:
      return "navigating";
    case FlightState::kLanding:
      return "landing";
    case FlightState::kEmergency:
      return "emergency";
  }
  return "?";
}

const char* to_string(FlightSubState sub_state) {
  switch (sub_state) {
    case FlightSubState::kNone:
      return "none";
    case FlightSubState::kTakeOffPending:
      return "takeoff_pending";
    case FlightSubState::kBlindDescent:
      return "blind_descent";
    case FlightSubState::kGeofenceHold:
      return "geofence_hold";
    case FlightSubState::kGeofenceLanding:
      return "geofence_landing";
    case FlightSubState::kVisionHold:
      return "vision_hold";
  }
  return "?";
}

const char* to_string(CommandKind command) {
  switch (command) {
    case CommandKind::kNone:
      return "none";
    case CommandKind::kArm:
      return "arm";
    case CommandKind::kDisarm:
      return "disarm";
    case CommandKind::kTakeOff:
      return "takeoff";
    case CommandKind::kGoTo:
      return "goto";
    case CommandKind::kHold:
      return "hold";
    case CommandKind::kLand:
      return "land";
    case CommandKind::kStop:
      return "stop";
    case CommandKind::kReset:
      return "reset";
  }
  return "?";
}

const char* to_string(Failsafe failsafe) {
  switch (failsafe) {
    case Failsafe::kPoseStale:
      return "pose_stale";
    case Failsafe::kVisionLost:
      return "vision_lost";
    case Failsafe::kGeofence:
      return "geofence";
  }
  return "?";
}

const char* to_string(EventKind kind) {
  switch (kind) {
    case EventKind::kStateChanged:
      return "state_changed";
    case EventKind::kCommandAccepted:
      return "command_accepted";
    case EventKind::kCommandRejected:
      return "command_rejected";
    case EventKind::kFailsafeRaised:
      return "failsafe_raised";
    case EventKind::kFailsafeCleared:
      return "failsafe_cleared";
    case EventKind::kGoalReached:
      return "goal_reached";
    case EventKind::kStepGap:
      return "step_gap";
    case EventKind::kInputRejected:
      return "input_rejected";
  }
  return "?";
}

const char* to_string(Reason reason) {
  switch (reason) {
    case Reason::kNone:
      return "none";
    case Reason::kCommand:
      return "command";
    case Reason::kNotInThisState:
      return "command not allowed in this state";
    case Reason::kPoseStale:
      return "no fresh pose";
    case Reason::kUnlockPending:
      return "zero-thrust unlock still streaming";
    case Reason::kHeightOutOfRange:
      return "height below the minimum or above the geofence";
    case Reason::kGoalOutsideGeofence:
      return "goal outside the geofence";
    case Reason::kGoalNotFinite:
      return "goal is not finite";
    case Reason::kTakeoffComplete:
      return "take-off height reached";
    case Reason::kTakeoffTimeout:
      return "take-off timed out";
    case Reason::kGoalReached:
      return "goal reached";
    case Reason::kTouchdown:
      return "touchdown";
    case Reason::kArmTimeout:
      return "armed too long without take-off";
    case Reason::kPoseLost:
      return "pose lost: controlled descent";
    case Reason::kPoseRecovered:
      return "pose recovered: hover";
    case Reason::kBlindDescentDone:
      return "controlled descent finished";
    case Reason::kVisionStale:
      return "vision result stale";
    case Reason::kVisionInliersLow:
      return "too few inliers";
    case Reason::kVisionHoldTimeout:
      return "held for vision too long: land";
    case Reason::kGeofenceBreach:
      return "geofence breach";
    case Reason::kGeofenceLand:
      return "geofence: landing after the hover";
    case Reason::kNonFinite:
      return "non-finite input";
    case Reason::kTimeWentBack:
      return "time went backwards";
  }
  return "?";
}

}  // namespace fbpf::core::control
