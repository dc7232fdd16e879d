#include "core/control/params.hpp"

#include <cmath>
#include <optional>
#include <string>

#include "core/common/range_error.hpp"

namespace fbpf::core::control {

namespace {

// Collects the first failed check; each check names the dotted key relative to [control].
class Checker {
 public:
  void in(const char* key, double value, double min, double max, const char* text) {
    if (!error_ && !(std::isfinite(value) && value >= min && value <= max)) {
      fail(key, value, text);
    }
  }
  void positive(const char* key, double value) {
    if (!error_ && !(std::isfinite(value) && value > 0.0)) {
      fail(key, value, "> 0 and finite");
    }
  }
  void non_negative(const char* key, double value) {
    if (!error_ && !(std::isfinite(value) && value >= 0.0)) {
      fail(key, value, ">= 0 and finite");
    }
  }
  void rule(bool ok, const char* key, const char* message) {
    if (!error_ && !ok) {
      error_ = Error{std::string(key) + ": " + message, key};
    }
  }
  void pid(const std::string& prefix, const PidParams& p) {
    if (error_) {
      return;
    }
    const std::string kp = prefix + ".kp";
    const std::string ki = prefix + ".ki";
    const std::string kd = prefix + ".kd";
    const std::string il = prefix + ".integral_limit";
    const std::string ol = prefix + ".output_limit";
    const std::string dc = prefix + ".derivative_cutoff_hz";
    const std::string ib = prefix + ".integral_band";
    non_negative(kp.c_str(), p.kp);
    non_negative(ki.c_str(), p.ki);
    non_negative(kd.c_str(), p.kd);
    non_negative(il.c_str(), p.integral_limit);
    positive(ol.c_str(), p.output_limit);
    positive(dc.c_str(), p.derivative_cutoff_hz);
    non_negative(ib.c_str(), p.integral_band);
  }
  Expected<void> result() const {
    if (error_) {
      return make_error(error_->message, error_->field);
    }
    return {};
  }

 private:
  void fail(const char* key, double value, const char* text) {
    error_ = range_error(key, value, text).error();
  }
  std::optional<Error> error_;
};

constexpr double kMs = static_cast<double>(kNsPerMs);

double ms(std::int64_t ns) {
  return static_cast<double>(ns) / kMs;
}

}  // namespace

Expected<void> validate(const ControlParams& p) {
  Checker c;
  const VehicleParams& v = p.vehicle;
  c.positive("vehicle.mass_kg", v.mass_kg);
  c.positive("vehicle.max_thrust_n", v.max_thrust_n);
  c.in("vehicle.hover_thrust", v.hover_thrust, kFirmwareThrustDeadband, kFirmwareThrustMax,
       "in [1000, 60000]");
  c.in("vehicle.thrust_min", v.thrust_min, kFirmwareThrustDeadband, kFirmwareThrustMax,
       "in [1000, 60000]");
  c.in("vehicle.thrust_max", v.thrust_max, kFirmwareThrustDeadband, kFirmwareThrustMax,
       "in [1000, 60000]");
  c.rule(v.thrust_min < v.hover_thrust && v.hover_thrust < v.thrust_max, "vehicle.hover_thrust",
         "must lie strictly between thrust_min and thrust_max");
  c.rule(v.max_thrust_n > v.mass_kg * kGravityMps2, "vehicle.max_thrust_n",
         "must exceed mass_kg * g (the vehicle could not hover)");
  c.in("vehicle.max_tilt_deg", v.max_tilt_rad / kDegToRad, 1.0, 45.0, "in [1, 45] degrees");
  c.non_negative("vehicle.yaw_kp", v.yaw_kp_per_s);
  c.in("vehicle.max_yaw_rate_dps", v.max_yaw_rate_rad_s / kDegToRad, 0.0, 360.0,
       "in [0, 360] deg/s");
  c.pid("velocity_pid", p.velocity_pid);
  c.pid("vertical_velocity_pid", p.vertical_velocity_pid);
  c.non_negative("altitude.kp", p.altitude.kp_per_s);
  c.positive("altitude.max_speed_mps", p.altitude.max_speed_mps);
  c.non_negative("position.kp", p.position.kp_per_s);
  c.positive("position.max_speed_mps", p.position.max_speed_mps);

  const GoalParams& g = p.goal;
  c.in("goal.cruise_speed_mps", g.cruise_speed_mps, 0.01, 3.0, "in [0.01, 3] m/s");
  c.positive("goal.slowdown_radius_m", g.slowdown_radius_m);
  c.non_negative("goal.min_speed_mps", g.min_speed_mps);
  c.rule(g.min_speed_mps <= g.cruise_speed_mps, "goal.min_speed_mps",
         "must not exceed cruise_speed_mps");
  c.positive("goal.goal_radius_m", g.goal_radius_m);

  const ShapingParams& s = p.shaping;
  c.positive("shaping.feature_cutoff_hz", s.feature_cutoff_hz);
  c.positive("shaping.velocity_cutoff_hz", s.velocity_cutoff_hz);
  const LambdaAdaptParams& a = s.lambda_adapt;
  c.in("lambda_adapt.lambda_min", a.lambda_min, 0.0, 1.0, "in [0, 1]");
  c.in("lambda_adapt.lambda_max", a.lambda_max, 0.0, 1.0, "in [0, 1]");
  c.rule(a.lambda_min <= a.lambda_max, "lambda_adapt.lambda_min", "must not exceed lambda_max");
  c.in("lambda_adapt.raise_rate_per_s", a.raise_rate_per_s, 0.0, 10.0, "in [0, 10] per second");
  c.in("lambda_adapt.lower_rate_per_s", a.lower_rate_per_s, 0.0, 10.0, "in [0, 10] per second");
  c.in("lambda_adapt.relax_rate_per_s", a.relax_rate_per_s, 0.0, 10.0, "in [0, 10] per second");
  c.in("lambda_adapt.stall_ratio", a.stall_ratio, 0.0, 1.0, "in [0, 1]");
  c.positive("lambda_adapt.progress_cutoff_hz", a.progress_cutoff_hz);
  c.in("lambda_adapt.thin_inliers", static_cast<double>(a.thin_inliers), 0.0, 10000.0,
       "in [0, 10000]");

  const FlightParams& f = p.flight;
  c.positive("flight.min_height_m", f.min_height_m);
  c.positive("flight.takeoff_height_m", f.takeoff_height_m);
  c.rule(f.takeoff_height_m >= f.min_height_m, "flight.takeoff_height_m",
         "must be at least min_height_m");
  c.positive("flight.climb_speed_mps", f.climb_speed_mps);
  c.positive("flight.descent_speed_mps", f.descent_speed_mps);
  c.positive("flight.takeoff_tolerance_m", f.takeoff_tolerance_m);
  c.in("flight.takeoff_timeout_ms", ms(f.takeoff_timeout_ns), 100.0, 600000.0,
       "in [100, 600000] ms");
  c.positive("flight.touchdown_height_m", f.touchdown_height_m);
  c.rule(f.touchdown_height_m < f.min_height_m, "flight.touchdown_height_m",
         "must be below min_height_m");
  c.in("flight.touchdown_settle_ms", ms(f.touchdown_settle_ns), 100.0, 60000.0,
       "in [100, 60000] ms");
  c.in("flight.land_timeout_ms", ms(f.land_timeout_ns), 1000.0, 600000.0, "in [1000, 600000] ms");
  c.in("flight.unlock_ms", ms(f.unlock_ns), 20.0, 5000.0, "in [20, 5000] ms");
  c.in("flight.arm_timeout_ms", ms(f.arm_timeout_ns), 100.0, 3600000.0, "in [100, 3600000] ms");

  const FailsafeParams& s2 = p.failsafe;
  c.in("failsafe.pose_stale_ms", ms(s2.pose_stale_ns), 10.0, 1000.0, "in [10, 1000] ms");
  c.in("failsafe.pose_recover_ms", ms(s2.pose_recover_ns), 0.0, 10000.0, "in [0, 10000] ms");
  c.in("failsafe.vision_stale_ms", ms(s2.vision_stale_ns), 10.0, 10000.0, "in [10, 10000] ms");
  if (auto ok = vision::validate(s2.localization); !ok) {
    c.rule(false, ("failsafe.localization." + ok.error().field).c_str(),
           ok.error().message.substr(ok.error().field.size() + 2).c_str());
  }
  c.in("failsafe.recover_inliers", static_cast<double>(s2.recover_inliers), 0.0, 10000.0,
       "in [0, 10000]");
  c.rule(s2.recover_inliers >= s2.localization.min_inliers, "failsafe.recover_inliers",
         "must be at least the localization rule's min_inliers (hysteresis)");
  c.in("failsafe.vision_recover_ms", ms(s2.vision_recover_ns), 0.0, 10000.0, "in [0, 10000] ms");
  c.in("failsafe.vision_hold_timeout_ms", ms(s2.vision_hold_timeout_ns), 0.0, 3600000.0,
       "in [0, 3600000] ms");
  c.positive("failsafe.blind_descent_speed_mps", s2.blind_descent_speed_mps);
  c.positive("failsafe.blind_descent_accel_mps2", s2.blind_descent_accel_mps2);
  c.rule(s2.blind_descent_accel_mps2 < kGravityMps2, "failsafe.blind_descent_accel_mps2",
         "must be below g");
  c.in("failsafe.max_step_gap_ms", ms(s2.max_step_gap_ns), 1.0, ms(kFirmwareWatchdogNs) / 2.0,
       "in [1, 250] ms (well inside the 500 ms watchdog)");
  c.in("failsafe.min_takeoff_voltage_v", s2.min_takeoff_voltage_v, 0.0, 4.35,
       "in [0, 4.35] V (a 1S LiPo; 0 = no check)");
  c.in("failsafe.battery_stale_ms", ms(s2.battery_stale_ns), 100.0, 60000.0, "in [100, 60000] ms");
  c.in("failsafe.link_lost_ms", ms(s2.link_lost_ns), 0.0, 10000.0, "in [0, 10000] ms (0 = off)");

  const GeofenceParams& z = p.geofence;
  c.non_negative("geofence.margin_m", z.margin_m);
  c.rule(z.x_min_m + 2.0 * z.margin_m < z.x_max_m, "geofence.x_max_m",
         "must exceed x_min_m by more than twice the margin");
  c.rule(z.y_min_m + 2.0 * z.margin_m < z.y_max_m, "geofence.y_max_m",
         "must exceed y_min_m by more than twice the margin");
  c.rule(std::isfinite(z.x_min_m) && std::isfinite(z.x_max_m) && std::isfinite(z.y_min_m) &&
             std::isfinite(z.y_max_m),
         "geofence.x_min_m", "fence bounds must be finite");
  c.positive("geofence.z_max_m", z.z_max_m);
  c.in("geofence.hover_ms", ms(z.hover_ns), 0.0, 600000.0, "in [0, 600000] ms");
  return c.result();
}

}  // namespace fbpf::core::control
