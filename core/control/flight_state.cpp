#include "core/control/flight_state.hpp"

#include <array>

#include "core/common/enum_names.hpp"

namespace fbpf::core::control {

namespace {

// Each table in its enumeration's order (the static_asserts keep the sizes in step).
constexpr std::array<const char*, 7> kFlightStateNames = {
    "idle", "armed", "taking_off", "hovering", "navigating", "landing", "emergency"};
static_assert(kFlightStateNames.size() == static_cast<std::size_t>(FlightState::kEmergency) + 1);
constexpr std::array<const char*, 8> kFlightSubStateNames = {
    "none",        "takeoff_pending", "blind_descent",    "geofence_hold", "geofence_landing",
    "vision_hold", "battery_landing", "link_lost_landing"};
static_assert(kFlightSubStateNames.size() ==
              static_cast<std::size_t>(FlightSubState::kLinkLostLanding) + 1);
constexpr std::array<const char*, 9> kCommandKindNames = {
    "none", "arm", "disarm", "takeoff", "goto", "hold", "land", "stop", "reset"};
static_assert(kCommandKindNames.size() == static_cast<std::size_t>(CommandKind::kReset) + 1);
constexpr std::array<const char*, 5> kFailsafeNames = {"pose_stale", "vision_lost", "geofence",
                                                       "battery_low", "link_lost"};
static_assert(kFailsafeNames.size() == static_cast<std::size_t>(Failsafe::kLinkLost) + 1);
constexpr std::array<const char*, 8> kEventKindNames = {
    "state_changed",    "command_accepted", "command_rejected", "failsafe_raised",
    "failsafe_cleared", "goal_reached",     "step_gap",         "input_rejected"};
static_assert(kEventKindNames.size() == static_cast<std::size_t>(EventKind::kInputRejected) + 1);
constexpr std::array<const char*, 29> kReasonNames = {
    "none",
    "command",
    "command not allowed in this state",
    "no fresh pose",
    "zero-thrust unlock still streaming",
    "height below the minimum or above the geofence",
    "goal outside the geofence",
    "goal is not finite",
    "take-off height reached",
    "take-off timed out",
    "goal reached",
    "touchdown",
    "landing timed out: motors off",
    "armed too long without take-off",
    "pose lost: controlled descent",
    "pose recovered: hover",
    "controlled descent finished",
    "vision result stale",
    "too few inliers",
    "held for vision too long: land",
    "geofence breach",
    "geofence: landing after the hover",
    "non-finite input",
    "time went backwards",
    "stamped in the future",
    "battery low: land",
    "battery below the take-off voltage",
    "radio link lost: land",
    "radio link back"};
static_assert(kReasonNames.size() == static_cast<std::size_t>(Reason::kLinkRecovered) + 1);

}  // namespace

const char* to_string(FlightState state) {
  return enum_name(kFlightStateNames, state);
}

const char* to_string(FlightSubState sub_state) {
  return enum_name(kFlightSubStateNames, sub_state);
}

const char* to_string(CommandKind command) {
  return enum_name(kCommandKindNames, command);
}

const char* to_string(Failsafe failsafe) {
  return enum_name(kFailsafeNames, failsafe);
}

const char* to_string(EventKind kind) {
  return enum_name(kEventKindNames, kind);
}

const char* to_string(Reason reason) {
  return enum_name(kReasonNames, reason);
}

}  // namespace fbpf::core::control
