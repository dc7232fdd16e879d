// Parameters of the flight controller (core/control): vehicle, loops, goal law, command
// shaping, flight phases, failsafes, geofence. Every field carries its unit; durations are
// int64 nanoseconds, angles radians. config/fbpf.toml documents the [control] tables that fill
// this (in milliseconds and degrees where that reads better).
// Thread context: plain data; validate() is reentrant.
#pragma once

#include <cstdint>

#include "core/common/expected.hpp"
#include "core/common/units.hpp"
#include "core/vision/localization.hpp"

namespace fbpf::core::control {

constexpr double kGravityMps2 = 9.81;
// The legacy RPYT thrust field is a u16; the firmware clamps it to 60000 and treats < 1000 as 0.
constexpr double kThrustCommandFull = 65535.0;
constexpr double kFirmwareThrustMax = 60000.0;
constexpr double kFirmwareThrustDeadband = 1000.0;
// The firmware levels out after 500 ms without a setpoint (docs/crtp.md §3.6).
constexpr std::int64_t kFirmwareWatchdogNs = 500 * kNsPerMs;

// What step() streams to the Crazyflie.
enum class OutputMode : std::uint8_t {
  // Legacy roll/pitch/yaw-rate/thrust (port 3 ch 0): the inner loops run here.
  kRpyt,
  // Generic setpoint velocity_world (port 7 type 8) plus the external pose (port 6 ch 1 type 8):
  // the onboard controller and estimator close the loops.
  kVelocityWorld,
};

// What navigation does while vision is stale or lost.
enum class VisionLossAction : std::uint8_t {
  kGoalOnly,  // fly the goal velocity alone (λ = 1)
  kHold,      // hover where vision was lost until it recovers (or the hold times out)
};

// Physical vehicle model shared with the simulator's plant: thrust in newtons is
// command / 65535 · max_thrust_n (linear), hovering needs mass·g.
struct VehicleParams {
  double mass_kg = 0.032;
  // Total thrust of the four motors at command 65535, N.
  double max_thrust_n = 0.60;
  // Initial estimate of the command that hovers (mass·g / max_thrust_n · 65535 ≈ 34290).
  double hover_thrust = 34290.0;
  // Command range while flying: below ~1000 the firmware stops the motors; it caps at 60000.
  double thrust_min = 10001.0;
  double thrust_max = 60000.0;
  // Largest tilt (roll/pitch combined) commanded, rad.
  double max_tilt_rad = 15.0 * kDegToRad;
  // Yaw hold: yaw rate = yaw_kp · (yaw_sp − yaw), clamped to ±max_yaw_rate.
  double yaw_kp_per_s = 2.0;
  double max_yaw_rate_rad_s = 90.0 * kDegToRad;
};

// One PID loop: u = kp·e + ki·∫e − kd·d(measurement)/dt (derivative on measurement), the
// integral term clamped to ±integral_limit and frozen while the output saturates towards the
// error's sign (anti-windup), u clamped to ±output_limit. With integral_band > 0 the integrator
// sees e clamped to ±integral_band (integral separation: a large step charges it slowly, a
// steady offset beyond the band still integrates away).
struct PidParams {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
  double integral_limit = 0.0;  // bound on ki·∫e, output units
  double output_limit = 0.0;    // > 0, output units
  double integral_band = 0.0;   // error units; 0 = no clamping
  // First-order low-pass on the finite-difference derivative (when no rate is supplied), Hz.
  double derivative_cutoff_hz = 10.0;
};

// Horizontal velocity loop: velocity error (m/s) → world acceleration (m/s²).
inline PidParams default_velocity_pid() {
  return {.kp = 6.0,
          .ki = 1.0,
          .kd = 0.0,
          .integral_limit = 1.0,
          .output_limit = 2.5,
          .integral_band = 0.0,
          .derivative_cutoff_hz = 10.0};
}

// Vertical velocity loop of the altitude cascade: vz error (m/s) → vertical acceleration
// (m/s²); its integral is the hover-thrust correction.
inline PidParams default_vertical_velocity_pid() {
  return {.kp = 5.0,
          .ki = 2.0,
          .kd = 0.0,
          .integral_limit = 3.0,
          .output_limit = 5.0,
          .integral_band = 0.0,
          .derivative_cutoff_hz = 10.0};
}

// Altitude: height error → vertical velocity setpoint = ramp rate + kp · error, clamped to
// ±max_speed; the vertical velocity PID follows it.
struct AltitudeParams {
  double kp_per_s = 2.5;
  double max_speed_mps = 0.5;
};

// Position hold (hover, take-off, landing): velocity setpoint = kp · position error, saturated.
struct PositionParams {
  double kp_per_s = 1.5;
  double max_speed_mps = 0.5;
};

// The goal law: v_g towards the goal with speed min(cruise, max(min_speed, cruise·d/slowdown)),
// d the horizontal distance; the goal is reached inside goal_radius.
struct GoalParams {
  double cruise_speed_mps = 0.3;
  double slowdown_radius_m = 0.5;  // the P law's saturation distance (kp = cruise / this)
  double min_speed_mps = 0.05;     // floor of the approach speed outside the goal radius
  double goal_radius_m = 0.15;
};

// The paper's future work: λ adapted while flying. With λ < 0.5 the vehicle stalls at a texture
// edge when its features lie behind it (v̄ = (2λ−1)ĝ, docs/experiment.md). Rule, per step
// of dt seconds, λ starting at the [fbpf] λ₀:
//   inliers < thin_inliers                          → λ −= lower_rate·dt   (stay on texture)
//   else progress < stall_ratio · commanded speed   → λ += raise_rate·dt   (escape the stall)
//   else                                            → λ moves towards λ₀ by relax_rate·dt
// then λ is clamped to [lambda_min, lambda_max]. Progress is the estimated velocity along the
// goal direction, low-passed at progress_cutoff_hz. λ resets to λ₀ when navigation starts.
struct LambdaAdaptParams {
  bool enabled = false;
  double lambda_min = 0.1;
  double lambda_max = 0.8;
  double raise_rate_per_s = 0.2;
  double lower_rate_per_s = 0.4;
  double relax_rate_per_s = 0.05;
  double stall_ratio = 0.3;
  double progress_cutoff_hz = 0.5;
  std::int64_t thin_inliers = 50;
};

// Command shaping: the blend with the feature action.
struct ShapingParams {
  // Cutoff of the first-order low-pass on the feature action (the paper: 20 Hz).
  double feature_cutoff_hz = 20.0;
  // Low-pass on the finite-difference velocity estimate from poses (when poses carry none).
  double velocity_cutoff_hz = 15.0;
  LambdaAdaptParams lambda_adapt;
};

// Take-off, hover and landing.
struct FlightParams {
  double takeoff_height_m = 0.5;  // above the ground height recorded at arming
  double min_height_m = 0.15;     // lowest take-off/goal height accepted
  double climb_speed_mps = 0.3;
  double descent_speed_mps = 0.2;
  double takeoff_tolerance_m = 0.05;
  std::int64_t takeoff_timeout_ns = 10 * kNsPerS;  // then land
  double touchdown_height_m = 0.05;                // above ground: motors off, back to Idle
  // Touchdown on something higher than the ground (a vehicle landing over an obstacle): the
  // altitude setpoint at the ground, the commanded thrust below half the hover thrust (or not
  // the host's: the velocity output mode) and the height steady within touchdown_height_m for
  // this long.
  std::int64_t touchdown_settle_ns = 1 * kNsPerS;
  std::int64_t land_timeout_ns = 30 * kNsPerS;  // landing longer than this: motors off
  // Zero-thrust setpoints streamed in Armed before take-off may start (unlocks the firmware).
  std::int64_t unlock_ns = 200 * kNsPerMs;
  std::int64_t arm_timeout_ns = 30 * kNsPerS;  // Armed without take-off → Idle
};

struct FailsafeParams {
  std::int64_t pose_stale_ns = 100 * kNsPerMs;    // pose older than this → stale
  std::int64_t pose_recover_ns = 200 * kNsPerMs;  // fresh this long → recovered
  std::int64_t vision_stale_ns = 300 * kNsPerMs;  // no new result this long → lost at once
  // Vision lost: the one localization rule (core/vision/localization.hpp), counted over the
  // frames step() receives. The configuration's [localization] table sets it.
  vision::LocalizationRule localization;
  std::int64_t recover_inliers = 40;                // at or above, for vision_recover_ns: recovered
  std::int64_t vision_recover_ns = 300 * kNsPerMs;  // recovered this long → cleared
  VisionLossAction vision_action = VisionLossAction::kGoalOnly;
  std::int64_t vision_hold_timeout_ns = 10 * kNsPerS;  // kHold: then land; 0 = hold forever
  // Controlled descent without pose: level attitude, thrust for a descent at this speed
  // reached with this acceleration, from the last known height; then motors off.
  double blind_descent_speed_mps = 0.3;
  double blind_descent_accel_mps2 = 1.0;
  // step() calls further apart than this raise a StepGap event; ≤ 250 ms (half the firmware's
  // 500 ms watchdog). dt used by the loops is clamped to it.
  std::int64_t max_step_gap_ns = 100 * kNsPerMs;
  // The battery, as the firmware reports it over the CRTP log (VehicleInput; docs/daemon.md):
  // airborne with pm.state low power (the firmware's own threshold: pm.vbat below
  // pm.lowVoltage for 5 s) or shutdown → land; a take-off is refused while pm.state is low or
  // pm.vbat is below min_takeoff_voltage_v (0: no voltage check). Battery readings older than
  // battery_stale_ns are not judged (nor are absent ones: a firmware without the variables).
  bool battery_land = true;
  double min_takeoff_voltage_v = 3.6;
  std::int64_t battery_stale_ns = 5 * kNsPerS;
  // The radio link (VehicleInput::link_alive_ns): nothing delivered for this long while
  // airborne → land, so that whatever the link carries when it comes back is a landing (the
  // firmware itself levels out after 500 ms without a setpoint and stops the motors after 2 s).
  // 0 = off.
  std::int64_t link_lost_ns = 500 * kNsPerMs;
};

// Axis-aligned box in the world frame. Goals and heights outside the box less its margin are
// rejected; a breach hovers at the nearest point twice the margin inside, then lands.
struct GeofenceParams {
  bool enabled = true;
  double x_min_m = -0.5;
  double x_max_m = 4.5;
  double y_min_m = -0.5;
  double y_max_m = 3.5;
  double z_max_m = 2.0;
  double margin_m = 0.1;                // hysteresis: cleared only this far inside
  std::int64_t hover_ns = 2 * kNsPerS;  // hover this long after a breach, then land
};

struct ControlParams {
  OutputMode output_mode = OutputMode::kRpyt;
  VehicleParams vehicle;
  PidParams velocity_pid = default_velocity_pid();
  AltitudeParams altitude;
  PidParams vertical_velocity_pid = default_vertical_velocity_pid();
  PositionParams position;
  GoalParams goal;
  ShapingParams shaping;
  FlightParams flight;
  FailsafeParams failsafe;
  GeofenceParams geofence;
};

// Checks every range and every cross-field rule; the error's field is the dotted key relative
// to [control] ("vehicle.mass_kg", "failsafe.max_step_gap_ms").
[[nodiscard]] Expected<void> validate(const ControlParams& params);

}  // namespace fbpf::core::control
