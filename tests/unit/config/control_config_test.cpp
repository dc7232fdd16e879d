// The [control] tables: every key read, errors naming file, line and key, the shipped file.
#include <filesystem>

#include <gtest/gtest.h>

#include "daemon/common/config.hpp"
#include "tests/support/config_errors.hpp"

namespace fbpf::config {
namespace {

using core::kDegToRad;
using core::kNsPerMs;

TEST(ControlConfig, AbsentTablesGiveDefaults) {
  const auto c = parse_config("", "empty.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->control.output_mode, core::control::OutputMode::kRpyt);
  EXPECT_DOUBLE_EQ(c->control.vehicle.mass_kg, 0.032);
  EXPECT_EQ(c->control.failsafe.pose_stale_ns, 100 * kNsPerMs);
}

TEST(ControlConfig, ReadsEveryKey) {
  const auto c = parse_config(R"(
[fbpf]
lambda = 0.3
[control]
output_mode = "velocity_world"
[control.vehicle]
mass_kg = 0.04
max_thrust_n = 0.7
hover_thrust = 36000
thrust_min = 12000
thrust_max = 59000
max_tilt_deg = 20
yaw_kp = 1.5
max_yaw_rate_dps = 45
[control.velocity_pid]
kp = 5
ki = 0.5
kd = 0.1
integral_limit = 0.8
output_limit = 2.0
integral_band = 0.2
derivative_cutoff_hz = 8
[control.vertical_velocity_pid]
kp = 4
ki = 1.5
kd = 0.2
integral_limit = 2.5
output_limit = 4.5
integral_band = 0.3
derivative_cutoff_hz = 9
[control.altitude]
kp = 2
max_speed_mps = 0.4
[control.position]
kp = 1.2
max_speed_mps = 0.6
[control.goal]
cruise_speed_mps = 0.4
slowdown_radius_m = 0.6
min_speed_mps = 0.04
goal_radius_m = 0.2
[control.shaping]
feature_cutoff_hz = 15
velocity_cutoff_hz = 12
[control.lambda_adapt]
enabled = true
lambda_min = 0.2
lambda_max = 0.7
raise_rate_per_s = 0.3
lower_rate_per_s = 0.5
relax_rate_per_s = 0.1
stall_ratio = 0.25
progress_cutoff_hz = 0.8
thin_inliers = 45
[control.flight]
takeoff_height_m = 0.6
min_height_m = 0.2
climb_speed_mps = 0.25
descent_speed_mps = 0.15
takeoff_tolerance_m = 0.04
takeoff_timeout_ms = 8000
touchdown_height_m = 0.04
touchdown_settle_ms = 1500
land_timeout_ms = 25000
unlock_ms = 300
arm_timeout_ms = 20000
[control.failsafe]
pose_stale_ms = 80
pose_recover_ms = 150
vision_stale_ms = 250
recover_inliers = 35
vision_recover_ms = 400
vision_action = "hold"
vision_hold_timeout_ms = 5000
blind_descent_speed_mps = 0.25
blind_descent_accel_mps2 = 0.8
max_step_gap_ms = 50
[control.geofence]
enabled = false
x_min_m = -1
x_max_m = 5
y_min_m = -1.5
y_max_m = 4
z_max_m = 2.5
margin_m = 0.2
hover_ms = 1500
)",
                              "all.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  const core::control::ControlParams& p = c->control;
  EXPECT_EQ(p.output_mode, core::control::OutputMode::kVelocityWorld);
  EXPECT_DOUBLE_EQ(p.vehicle.mass_kg, 0.04);
  EXPECT_DOUBLE_EQ(p.vehicle.max_thrust_n, 0.7);
  EXPECT_DOUBLE_EQ(p.vehicle.hover_thrust, 36000.0);
  EXPECT_DOUBLE_EQ(p.vehicle.thrust_min, 12000.0);
  EXPECT_DOUBLE_EQ(p.vehicle.thrust_max, 59000.0);
  EXPECT_NEAR(p.vehicle.max_tilt_rad, 20.0 * kDegToRad, 1e-15);
  EXPECT_DOUBLE_EQ(p.vehicle.yaw_kp_per_s, 1.5);
  EXPECT_NEAR(p.vehicle.max_yaw_rate_rad_s, 45.0 * kDegToRad, 1e-15);
  EXPECT_DOUBLE_EQ(p.velocity_pid.kp, 5.0);
  EXPECT_DOUBLE_EQ(p.velocity_pid.ki, 0.5);
  EXPECT_DOUBLE_EQ(p.velocity_pid.kd, 0.1);
  EXPECT_DOUBLE_EQ(p.velocity_pid.integral_limit, 0.8);
  EXPECT_DOUBLE_EQ(p.velocity_pid.output_limit, 2.0);
  EXPECT_DOUBLE_EQ(p.velocity_pid.integral_band, 0.2);
  EXPECT_DOUBLE_EQ(p.velocity_pid.derivative_cutoff_hz, 8.0);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.kp, 4.0);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.ki, 1.5);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.kd, 0.2);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.integral_limit, 2.5);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.output_limit, 4.5);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.integral_band, 0.3);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.derivative_cutoff_hz, 9.0);
  EXPECT_DOUBLE_EQ(p.altitude.kp_per_s, 2.0);
  EXPECT_DOUBLE_EQ(p.altitude.max_speed_mps, 0.4);
  EXPECT_DOUBLE_EQ(p.position.kp_per_s, 1.2);
  EXPECT_DOUBLE_EQ(p.position.max_speed_mps, 0.6);
  EXPECT_DOUBLE_EQ(p.goal.cruise_speed_mps, 0.4);
  EXPECT_DOUBLE_EQ(p.goal.slowdown_radius_m, 0.6);
  EXPECT_DOUBLE_EQ(p.goal.min_speed_mps, 0.04);
  EXPECT_DOUBLE_EQ(p.goal.goal_radius_m, 0.2);
  EXPECT_DOUBLE_EQ(p.shaping.feature_cutoff_hz, 15.0);
  EXPECT_DOUBLE_EQ(p.shaping.velocity_cutoff_hz, 12.0);
  const auto& a = p.shaping.lambda_adapt;
  EXPECT_TRUE(a.enabled);
  EXPECT_DOUBLE_EQ(a.lambda_min, 0.2);
  EXPECT_DOUBLE_EQ(a.lambda_max, 0.7);
  EXPECT_DOUBLE_EQ(a.raise_rate_per_s, 0.3);
  EXPECT_DOUBLE_EQ(a.lower_rate_per_s, 0.5);
  EXPECT_DOUBLE_EQ(a.relax_rate_per_s, 0.1);
  EXPECT_DOUBLE_EQ(a.stall_ratio, 0.25);
  EXPECT_DOUBLE_EQ(a.progress_cutoff_hz, 0.8);
  EXPECT_EQ(a.thin_inliers, 45);
  EXPECT_DOUBLE_EQ(p.flight.takeoff_height_m, 0.6);
  EXPECT_DOUBLE_EQ(p.flight.min_height_m, 0.2);
  EXPECT_DOUBLE_EQ(p.flight.climb_speed_mps, 0.25);
  EXPECT_DOUBLE_EQ(p.flight.descent_speed_mps, 0.15);
  EXPECT_DOUBLE_EQ(p.flight.takeoff_tolerance_m, 0.04);
  EXPECT_EQ(p.flight.takeoff_timeout_ns, 8000 * kNsPerMs);
  EXPECT_DOUBLE_EQ(p.flight.touchdown_height_m, 0.04);
  EXPECT_EQ(p.flight.touchdown_settle_ns, 1500 * kNsPerMs);
  EXPECT_EQ(p.flight.land_timeout_ns, 25000 * kNsPerMs);
  EXPECT_EQ(p.flight.unlock_ns, 300 * kNsPerMs);
  EXPECT_EQ(p.flight.arm_timeout_ns, 20000 * kNsPerMs);
  const auto& f = p.failsafe;
  EXPECT_EQ(f.pose_stale_ns, 80 * kNsPerMs);
  EXPECT_EQ(f.pose_recover_ns, 150 * kNsPerMs);
  EXPECT_EQ(f.vision_stale_ns, 250 * kNsPerMs);
  EXPECT_EQ(f.recover_inliers, 35);
  EXPECT_EQ(f.vision_recover_ns, 400 * kNsPerMs);
  EXPECT_EQ(f.vision_action, core::control::VisionLossAction::kHold);
  EXPECT_EQ(f.vision_hold_timeout_ns, 5000 * kNsPerMs);
  EXPECT_DOUBLE_EQ(f.blind_descent_speed_mps, 0.25);
  EXPECT_DOUBLE_EQ(f.blind_descent_accel_mps2, 0.8);
  EXPECT_EQ(f.max_step_gap_ns, 50 * kNsPerMs);
  const auto& g = p.geofence;
  EXPECT_FALSE(g.enabled);
  EXPECT_DOUBLE_EQ(g.x_min_m, -1.0);
  EXPECT_DOUBLE_EQ(g.x_max_m, 5.0);
  EXPECT_DOUBLE_EQ(g.y_min_m, -1.5);
  EXPECT_DOUBLE_EQ(g.y_max_m, 4.0);
  EXPECT_DOUBLE_EQ(g.z_max_m, 2.5);
  EXPECT_DOUBLE_EQ(g.margin_m, 0.2);
  EXPECT_EQ(g.hover_ns, 1500 * kNsPerMs);
}

void expect_error(const std::string& text, const std::string& where) {
  testing::expect_error_naming(text, where);
}

TEST(ControlConfig, ErrorsNameFileLineAndKey) {
  expect_error("[control.vehicle]\nmass_kg = -1\n", "cfg.toml:2: control.vehicle.mass_kg");
  expect_error("[control.failsafe]\n\nmax_step_gap_ms = 400\n",
               "cfg.toml:3: control.failsafe.max_step_gap_ms");
  expect_error("[control]\noutput_mode = \"thrust\"\n", "control.output_mode");
  expect_error("[control.goal]\ncruise_speed = 1\n", "cfg.toml:2: control.goal.cruise_speed");
  expect_error("[control.failsafe]\nvision_action = \"land\"\n", "control.failsafe.vision_action");
  expect_error("[control.lambda_adapt]\nthin_inliers = 1.5\n", "control.lambda_adapt.thin_inliers");
  expect_error("[control.geofence]\nenabled = 1\n", "control.geofence.enabled");
  expect_error("[control]\nvehicle = 3\n", "control.vehicle");
  // Cross-field rules land on the key they name, with its line.
  expect_error("[localization]\nmin_inliers = 50\n[control.failsafe]\nrecover_inliers = 40\n",
               "cfg.toml:4: control.failsafe.recover_inliers");
  expect_error("[control.vehicle]\nmax_thrust_n = 0.2\n",
               "cfg.toml:2: control.vehicle.max_thrust_n");
  expect_error("[control.goal]\nmin_speed_mps = 2\ncruise_speed_mps = 1\n",
               "cfg.toml:2: control.goal.min_speed_mps");
}

// The file's ranges are validate()'s: the reader reports validate()'s own message at the key.
TEST(ControlConfig, ValidateIsTheOneRangeCheck) {
  const auto c = parse_config("[control.flight]\n\ntakeoff_timeout_ms = 50\n", "cfg.toml");
  ASSERT_FALSE(c.has_value());
  core::control::ControlParams p;
  p.flight.takeoff_timeout_ns = 50 * kNsPerMs;
  const auto v = core::control::validate(p);
  ASSERT_FALSE(v.has_value());
  EXPECT_EQ(v.error().field, "flight.takeoff_timeout_ms");
  EXPECT_EQ(v.error().message,
            "flight.takeoff_timeout_ms: 50 is out of range: must be in [100, 600000] ms");
  EXPECT_EQ(c.error().message,
            "cfg.toml:3: control.flight.takeoff_timeout_ms: 50 is out of range: must be in "
            "[100, 600000] ms");
  // Types stay the reader's: a value the field cannot hold never reaches validate().
  expect_error("[control.flight]\nunlock_ms = inf\n",
               "cfg.toml:2: control.flight.unlock_ms: expected a finite number");
}

// One table sets the "localization lost" rule for the tracker and the vision failsafe; the old
// per-component keys are gone.
TEST(ControlConfig, OneLocalizationRule) {
  const auto c = parse_config("[localization]\nmin_inliers = 25\nframes = 5\n", "cfg.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->localization.min_inliers, 25);
  EXPECT_EQ(c->localization.frames, 5);
  EXPECT_EQ(c->vision.tracker.localization.min_inliers, 25);
  EXPECT_EQ(c->vision.tracker.localization.frames, 5);
  EXPECT_EQ(c->control.failsafe.localization.min_inliers, 25);
  EXPECT_EQ(c->control.failsafe.localization.frames, 5);
  expect_error("[localization]\nframes = 0\n",
               "cfg.toml:2: localization.frames: 0 is out of range: must be in [1, 1000]");
  expect_error("[vision]\nlost_below_inliers = 30\n", "cfg.toml:2: vision.lost_below_inliers");
  expect_error("[control.failsafe]\nlost_inliers = 30\n",
               "cfg.toml:2: control.failsafe.lost_inliers: unknown key");
}

TEST(ControlConfig, ShippedFileDocumentsTheDefaults) {
  const auto c = load_config(std::filesystem::path(FBPF_SOURCE_DIR) / "config" / "fbpf.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  const core::control::ControlParams d;
  const core::control::ControlParams& p = c->control;
  EXPECT_EQ(p.output_mode, d.output_mode);
  EXPECT_DOUBLE_EQ(p.vehicle.hover_thrust, d.vehicle.hover_thrust);
  EXPECT_NEAR(p.vehicle.max_tilt_rad, d.vehicle.max_tilt_rad, 1e-15);
  EXPECT_DOUBLE_EQ(p.velocity_pid.kp, d.velocity_pid.kp);
  EXPECT_DOUBLE_EQ(p.velocity_pid.output_limit, d.velocity_pid.output_limit);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.ki, d.vertical_velocity_pid.ki);
  EXPECT_DOUBLE_EQ(p.vertical_velocity_pid.integral_limit, d.vertical_velocity_pid.integral_limit);
  EXPECT_DOUBLE_EQ(p.altitude.kp_per_s, d.altitude.kp_per_s);
  EXPECT_DOUBLE_EQ(p.position.kp_per_s, d.position.kp_per_s);
  EXPECT_DOUBLE_EQ(p.goal.cruise_speed_mps, d.goal.cruise_speed_mps);
  EXPECT_DOUBLE_EQ(p.shaping.feature_cutoff_hz, d.shaping.feature_cutoff_hz);
  EXPECT_EQ(p.shaping.lambda_adapt.enabled, d.shaping.lambda_adapt.enabled);
  EXPECT_DOUBLE_EQ(p.shaping.lambda_adapt.lambda_max, d.shaping.lambda_adapt.lambda_max);
  EXPECT_EQ(p.shaping.lambda_adapt.thin_inliers, d.shaping.lambda_adapt.thin_inliers);
  EXPECT_DOUBLE_EQ(p.flight.touchdown_height_m, d.flight.touchdown_height_m);
  EXPECT_EQ(p.flight.touchdown_settle_ns, d.flight.touchdown_settle_ns);
  EXPECT_EQ(p.flight.land_timeout_ns, d.flight.land_timeout_ns);
  EXPECT_EQ(p.flight.unlock_ns, d.flight.unlock_ns);
  EXPECT_EQ(p.flight.arm_timeout_ns, d.flight.arm_timeout_ns);
  EXPECT_EQ(p.failsafe.pose_stale_ns, d.failsafe.pose_stale_ns);
  EXPECT_EQ(p.failsafe.vision_action, d.failsafe.vision_action);
  EXPECT_EQ(p.failsafe.max_step_gap_ns, d.failsafe.max_step_gap_ns);
  EXPECT_DOUBLE_EQ(p.geofence.x_max_m, d.geofence.x_max_m);
  EXPECT_EQ(p.geofence.hover_ns, d.geofence.hover_ns);
}

}  // namespace
}  // namespace fbpf::config
