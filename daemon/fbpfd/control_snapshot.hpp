// What the control thread publishes after each step (daemon/fbpfd/daemon_state.hpp's snapshot
// cell, for status and telemetry) and hands to the flight log (flight_log.hpp's FlightSample):
// plain data, copied bytewise.
// Thread context: written by the control thread; read through the cell and the ring.
#pragma once

#include <cstdint>

#include "core/control/flight_state.hpp"
#include "core/control/setpoint.hpp"

namespace fbpf::daemon {

namespace control = core::control;

// One navigation (goto accepted → goal reached or navigation left), judged as the experiment
// judges a trial: reached, and localized (no loss by the localization rule while navigating).
struct NavigationRecord {
  bool started = false;
  bool active = false;
  bool reached = false;
  bool localized = false;
  double goal_xy_m[2] = {0.0, 0.0};
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  std::int32_t frames = 0;  // vision results while navigating
  std::int32_t min_inliers = 0;
  std::int32_t lost_frames = 0;  // frames of a low-inlier run
  double path_m = 0.0;
  const char* end = "";  // static text: "goal", or the reason navigation ended
};

// The control thread's view after each step, for status and telemetry.
struct ControlSnapshot {
  std::int64_t t_ns = 0;
  control::FlightState state = control::FlightState::kIdle;
  control::FlightSubState sub_state = control::FlightSubState::kNone;
  std::uint32_t failsafes = 0;
  bool pose_valid = false;
  std::int64_t pose_age_ns = 0;
  double position_m[3] = {0.0, 0.0, 0.0};
  double velocity_mps[3] = {0.0, 0.0, 0.0};
  double yaw_rad = 0.0;
  double position_sp_m[3] = {0.0, 0.0, 0.0};
  double velocity_sp_mps[3] = {0.0, 0.0, 0.0};
  double goal_velocity_mps[2] = {0.0, 0.0};
  double blended[2] = {0.0, 0.0};
  double lambda = 0.0;
  double goal_distance_m = 0.0;
  bool vision_valid = false;
  std::int64_t vision_age_ns = 0;
  std::int32_t inliers = 0;
  control::SetpointKind setpoint_kind = control::SetpointKind::kRpyt;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
  std::uint16_t thrust = 0;
  double velocity_cmd_mps[3] = {0.0, 0.0, 0.0};
  NavigationRecord navigation;
  bool radio_connected = false;  // a radio worker exists (the link may still be failing)
  std::uint64_t commands = 0;    // commands stepped
  std::uint64_t events_dropped = 0;
  std::uint64_t step_events_dropped = 0;  // the controller's own EventList overflowed
  std::int64_t step_ns = 0;               // the last step's time
  // The vehicle's report as the step saw it (VehicleTelemetry), and the link's silence.
  bool battery_valid = false;
  double battery_v = 0.0;
  std::int8_t pm_state = 0;
  std::int64_t battery_age_ns = 0;
  bool estimate_valid = false;          // an onboard estimate and a pose to compare it with
  double estimate_error_m = 0.0;        // |onboard estimate − mocap position|
  double estimate_yaw_error_rad = 0.0;  // onboard yaw − mocap yaw, wrapped to (−π, π]
  std::int64_t estimate_age_ns = 0;
  std::int64_t link_silent_ns = -1;  // since the link last delivered; -1: never delivered
};

}  // namespace fbpf::daemon
