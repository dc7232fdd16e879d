#include "daemon/common/config.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "daemon/common/toml_reader.hpp"

namespace fbpf::config {

namespace {

// Marks a coefficient the file does not give.
constexpr double kNoValue = -1e300;

void read_fbpf(TableReader& t, core::pf::FieldParams& p) {
  using core::pf::kDegToRad;
  t.number("lambda", p.lambda, {.min = 0.0, .max = 1.0});
  double theta_cs_deg = p.theta_cs_hat_rad / kDegToRad;
  t.number("theta_cs_deg", theta_cs_deg,
           {.min = 0.0, .max = 360.0, .min_open = true, .max_open = true});
  p.theta_cs_hat_rad = theta_cs_deg * kDegToRad;
  t.number("r_px", p.r_px, {.min = 0.0});
  t.number("s_px", p.s_px, {.min = 0.0, .min_open = true});
  std::vector<double> pc;
  t.numbers("pc_px", pc, 2);
  if (pc.size() == 2) {
    p.pc_px = core::pf::Vec2(pc[0], pc[1]);
  }
  t.number("repulsive_weight", p.repulsive_weight, {.min = 0.0, .max = 1.0});
  t.check(core::pf::validate(p));
}

void read_mocap(TableReader& t, drivers::mocap::natnet::NatNetOptions& o) {
  constexpr std::int64_t kNsPerMs = 1'000'000;
  std::string uri = "natnet://" + o.server_ip + "?local=" + o.local_ip;
  t.string("uri", uri);
  if (auto ok = drivers::mocap::natnet::apply_natnet_uri(uri, o); !ok) {
    t.fail("uri", ok.error().message);
  }
  std::string version;
  t.string("natnet_version", version);
  if (!version.empty() && !core::proto::natnet::parse_version(version, o.forced_version)) {
    t.fail("natnet_version", "expected a NatNet version a.b[.c.d], got \"" + version + "\"");
  }
  std::string up_axis = o.up_axis == drivers::mocap::natnet::UpAxis::kYUp ? "y" : "z";
  t.choice("up_axis", up_axis, {"y", "z"});
  o.up_axis =
      up_axis == "y" ? drivers::mocap::natnet::UpAxis::kYUp : drivers::mocap::natnet::UpAxis::kZUp;
  auto milliseconds = [&](std::string_view key, std::int64_t& ns, std::int64_t min,
                          std::int64_t max) {
    std::int64_t ms = ns / kNsPerMs;
    t.integer(key, ms, min, max);
    ns = ms * kNsPerMs;
  };
  milliseconds("server_info_timeout_ms", o.server_info_timeout_ns, 1, 60'000);
  std::int64_t attempts = o.server_info_attempts;
  t.integer("server_info_attempts", attempts, 1, 100);
  o.server_info_attempts = static_cast<int>(attempts);
  milliseconds("keepalive_period_ms", o.keepalive_period_ns, 10, 60'000);
  milliseconds("echo_period_ms", o.echo_period_ns, 0, 60'000);
  milliseconds("malformed_log_interval_ms", o.malformed_log_interval_ns, 0, 3'600'000);
  std::int64_t receive_buffer = o.receive_buffer_bytes;
  t.integer("receive_buffer_bytes", receive_buffer, 65'536, 64 << 20);
  o.receive_buffer_bytes = static_cast<int>(receive_buffer);
  auto capacity = [&](std::string_view key, std::size_t& n, std::int64_t min, std::int64_t max) {
    auto value = static_cast<std::int64_t>(n);
    t.integer(key, value, min, max);
    n = static_cast<std::size_t>(value);
  };
  capacity("max_rigid_bodies", o.capacity.rigid_bodies, 1, 1024);
  capacity("max_markers", o.capacity.markers, 0, 65'536);
  capacity("max_model_rigid_bodies", o.model_capacity.rigid_bodies, 1, 4096);
  t.check(drivers::mocap::natnet::validate(o));
}

void read_radio(TableReader& t, drivers::radio::RadioConfig& r) {
  t.string("uri", r.uri);
  if (auto uri = drivers::radio::parse_link_uri(r.uri); !uri) {
    t.fail("uri", uri.error().message);
  }
  t.integer("power", r.power, 0, 3);
  t.integer("arc", r.arc, 0, 15);
  t.integer("ard_bytes", r.ard_bytes, 0, 32);
  t.integer("control_timeout_ms", r.control_timeout_ms, 1, 10000);
  t.integer("out_timeout_ms", r.out_timeout_ms, 1, 10000);
  t.integer("in_timeout_ms", r.in_timeout_ms, 1, 10000);
  t.integer("reopen_period_ms", r.reopen_period_ms, 0, 60000);
  t.integer("poll_period_ms", r.poll_period_ms, 1, 1000);
  t.integer("idle_wait_us", r.idle_wait_us, 10, 100000);
  t.integer("max_resends", r.max_resends, 0, 100000);
}

void read_camera(TableReader& t, drivers::camera::Options& o) {
  namespace cam = drivers::camera;
  t.string("uri", o.uri);
  if (auto uri = cam::parse_uri(o.uri); !uri) t.fail("uri", uri.error().message);
  std::int64_t v = o.width_px;
  t.integer("width_px", v, 16, 4096);
  o.width_px = static_cast<int>(v);
  v = o.height_px;
  t.integer("height_px", v, 16, 4096);
  o.height_px = static_cast<int>(v);
  std::string text = cam::to_string(o.format);
  t.choice("format", text, {"auto", "yuyv", "grey", "mjpeg"});
  if (auto f = cam::parse_format_choice(text)) o.format = *f;
  text = cam::field_option_name(o.field);
  t.choice("field", text, {"frame", "top", "bottom", "alternate"});
  if (auto f = cam::parse_field_option(text)) o.field = *f;
  v = o.input;
  t.integer("input", v, -1, 255);
  o.input = static_cast<int>(v);
  text = cam::to_string(o.standard);
  t.choice("standard", text, {"none", "ntsc", "pal"});
  if (auto s = cam::parse_standard(text)) o.standard = *s;
  v = o.buffers;
  t.integer("buffers", v, 2, 32);
  o.buffers = static_cast<int>(v);
  v = o.pool_slots;
  t.integer("pool_slots", v, 2, 64);
  o.pool_slots = static_cast<int>(v);
  t.integer("reopen_min_ms", o.reopen_min_ms, 1, 600000);
  t.integer("reopen_max_ms", o.reopen_max_ms, 1, 600000);
  t.number("rate_hz", o.rate_hz, {.max = 1000.0});
  t.boolean("loop", o.loop);
  t.integer("timeout_ms", o.timeout_ms, 1, 60000);
  t.check(cam::validate(o));
}

template <class Int>
void read_int(TableReader& t, std::string_view key, Int& out, std::int64_t min, std::int64_t max) {
  std::int64_t value = static_cast<std::int64_t>(out);
  t.integer(key, value, min, max);
  out = static_cast<Int>(value);
}

// An enumeration from its configuration name; `names[i]` names the value Enum(i).
template <class Enum>
void read_enum(TableReader& t, std::string_view key, Enum& out,
               const std::vector<std::string_view>& names) {
  std::string value(names[static_cast<std::size_t>(out)]);
  t.choice(key, value, names);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == value) out = static_cast<Enum>(i);
  }
}

// core/vision's errors start with the field's name, which the reader already prints.
Expected<void> without_field_prefix(const Expected<void>& validated) {
  if (validated) return validated;
  Error e = validated.error();
  const std::string prefix = e.field + ": ";
  if (e.message.starts_with(prefix)) e.message.erase(0, prefix.size());
  return Unexpected(std::move(e));
}

void read_vision(TableReader& t, VisionConfig& v) {
  using namespace core::vision;
  TrackerConfig& c = v.tracker;
  read_int(t, "max_features", c.max_features, 1, 2000);
  t.number("quality_level", c.quality_level, {.min = 0.0, .max = 1.0, .min_open = true});
  t.number("min_eigen_floor", c.min_eigen_floor, {.min = 0.0});
  t.number("min_distance_px", c.min_distance_px, {.min = 0.0, .max = 200.0});
  read_enum(t, "selection", c.selection, {"strongest", "grid"});
  read_int(t, "grid_cols", c.grid_cols, 1, 100);
  read_int(t, "grid_rows", c.grid_rows, 1, 100);
  read_enum(t, "policy", c.policy, {"paper", "refresh", "persistent"});
  read_int(t, "refresh_every_frames", c.refresh_every_frames, 1, 100000);
  read_int(t, "persistent_min_tracks", c.persistent_min_tracks, 0, 2000);
  read_int(t, "lk_window_px", c.lk_window_px, 5, 61);
  read_int(t, "lk_levels", c.lk_levels, 0, 6);
  read_int(t, "lk_max_iterations", c.lk_max_iterations, 1, 100);
  t.number("lk_epsilon_px", c.lk_epsilon_px, {.min = 0.0, .max = 10.0, .min_open = true});
  t.number("lk_min_eigen", c.lk_min_eigen, {.min = 0.0, .max = 1.0});
  t.number("fb_max_error_px", c.fb_max_error_px, {.min = 0.0, .max = 100.0});
  read_enum(t, "model", c.model, {"fundamental", "homography", "auto"});
  read_enum(t, "homography_solver", c.homography_solver, {"fbpf", "opencv_magsac"});
  t.number("homography_threshold_px", c.homography_threshold_px, {.min = 0.001, .max = 100.0});
  t.number("fundamental_threshold_px", c.fundamental_threshold_px, {.min = 0.001, .max = 100.0});
  t.number("ransac_confidence", c.ransac_confidence,
           {.min = 0.0, .max = 1.0, .min_open = true, .max_open = true});
  read_int(t, "ransac_max_iterations", c.ransac_max_iterations, 1, 100000);
  t.number("auto_homography_ratio", c.auto_homography_ratio, {.min = 0.0, .max = 1.0});
  read_int(t, "ransac_seed", c.ransac_seed, 0, std::numeric_limits<std::int64_t>::max());
  const char* parity = parity_name(c.field);
  std::string field = parity != nullptr ? parity : "none";
  t.choice("field", field, {"none", "even", "odd"});
  if (auto f = parse_parity(field)) c.field = *f;
  read_int(t, "lost_below_inliers", c.lost_below_inliers, 0, 2000);
  read_int(t, "lost_after_frames", c.lost_after_frames, 1, 1000);
  t.string("calibration", v.calibration_file);
  t.check(without_field_prefix(core::vision::validate(c)));
}

void read_camera_model(TableReader& t, VisionConfig& v) {
  using namespace core::vision;
  if (!t.present()) return;
  CameraParams p;
  read_enum(t, "model", p.lens, {"pinhole", "fisheye"});
  read_int(t, "width_px", p.width_px, 1, 16384);
  read_int(t, "height_px", p.height_px, 1, 16384);
  const Range positive{.min = 0.0, .min_open = true};
  t.number("fx_px", p.fx_px, positive);
  t.number("fy_px", p.fy_px, positive);
  t.number("cx_px", p.cx_px);
  t.number("cy_px", p.cy_px);
  // OpenCV's coefficient names; the count follows from the highest one given.
  const bool fisheye = p.lens == LensModel::kFisheyeKannalaBrandt;
  const std::vector<std::string_view> names =
      fisheye ? std::vector<std::string_view>{"k1", "k2", "k3", "k4"}
              : std::vector<std::string_view>{"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  int highest = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    double value = kNoValue;
    t.number(names[i], value);
    if (value != kNoValue) {
      p.distortion[i] = value;
      highest = static_cast<int>(i) + 1;
    }
  }
  if (fisheye) {
    p.distortion_count = highest > 0 ? 4 : 0;
  } else {
    p.distortion_count = highest == 0 ? 0 : highest <= 4 ? 4 : highest == 5 ? 5 : 8;
  }
  t.check(without_field_prefix(validate(p)));
  v.camera = p;
}

// [control]: the flight controller (core/control/params.hpp). Durations in ms, angles in deg.
void read_ms(TableReader& t, std::string_view key, std::int64_t& out_ns, double min_ms,
             double max_ms) {
  using core::control::kNsPerMs;
  double ms = static_cast<double>(out_ns) / static_cast<double>(kNsPerMs);
  t.number(key, ms, {.min = min_ms, .max = max_ms});
  out_ns = static_cast<std::int64_t>(std::llround(ms * static_cast<double>(kNsPerMs)));
}

void read_pid(TableReader& t, core::control::PidParams& p) {
  const Range non_negative{.min = 0.0};
  t.number("kp", p.kp, non_negative);
  t.number("ki", p.ki, non_negative);
  t.number("kd", p.kd, non_negative);
  t.number("integral_limit", p.integral_limit, non_negative);
  t.number("output_limit", p.output_limit, {.min = 0.0, .min_open = true});
  t.number("integral_band", p.integral_band, non_negative);
  t.number("derivative_cutoff_hz", p.derivative_cutoff_hz, {.min = 0.0, .min_open = true});
}

void read_control(TableReader& t, core::control::ControlParams& p) {
  using namespace core::control;
  const Range positive{.min = 0.0, .min_open = true};
  const Range non_negative{.min = 0.0};
  std::string mode = p.output_mode == OutputMode::kRpyt ? "rpyt" : "velocity_world";
  t.choice("output_mode", mode, {"rpyt", "velocity_world"});
  p.output_mode = mode == "rpyt" ? OutputMode::kRpyt : OutputMode::kVelocityWorld;

  TableReader vehicle = t.table("vehicle");
  VehicleParams& v = p.vehicle;
  vehicle.number("mass_kg", v.mass_kg, positive);
  vehicle.number("max_thrust_n", v.max_thrust_n, positive);
  vehicle.number("hover_thrust", v.hover_thrust, {.min = 1000.0, .max = 60000.0});
  vehicle.number("thrust_min", v.thrust_min, {.min = 1000.0, .max = 60000.0});
  vehicle.number("thrust_max", v.thrust_max, {.min = 1000.0, .max = 60000.0});
  double tilt_deg = v.max_tilt_rad / kDegToRad;
  vehicle.number("max_tilt_deg", tilt_deg, {.min = 1.0, .max = 45.0});
  v.max_tilt_rad = tilt_deg * kDegToRad;
  vehicle.number("yaw_kp", v.yaw_kp_per_s, non_negative);
  double yaw_rate_dps = v.max_yaw_rate_rad_s / kDegToRad;
  vehicle.number("max_yaw_rate_dps", yaw_rate_dps, {.min = 0.0, .max = 360.0});
  v.max_yaw_rate_rad_s = yaw_rate_dps * kDegToRad;

  TableReader velocity_pid = t.table("velocity_pid");
  read_pid(velocity_pid, p.velocity_pid);
  TableReader vertical_velocity_pid = t.table("vertical_velocity_pid");
  read_pid(vertical_velocity_pid, p.vertical_velocity_pid);

  TableReader altitude = t.table("altitude");
  altitude.number("kp", p.altitude.kp_per_s, non_negative);
  altitude.number("max_speed_mps", p.altitude.max_speed_mps, positive);
  TableReader position = t.table("position");
  position.number("kp", p.position.kp_per_s, non_negative);
  position.number("max_speed_mps", p.position.max_speed_mps, positive);

  TableReader goal = t.table("goal");
  goal.number("cruise_speed_mps", p.goal.cruise_speed_mps, {.min = 0.01, .max = 3.0});
  goal.number("slowdown_radius_m", p.goal.slowdown_radius_m, positive);
  goal.number("min_speed_mps", p.goal.min_speed_mps, non_negative);
  goal.number("goal_radius_m", p.goal.goal_radius_m, positive);

  TableReader shaping = t.table("shaping");
  shaping.number("feature_cutoff_hz", p.shaping.feature_cutoff_hz, positive);
  shaping.number("velocity_cutoff_hz", p.shaping.velocity_cutoff_hz, positive);

  TableReader adapt = t.table("lambda_adapt");
  LambdaAdaptParams& a = p.shaping.lambda_adapt;
  adapt.boolean("enabled", a.enabled);
  adapt.number("lambda_min", a.lambda_min, {.min = 0.0, .max = 1.0});
  adapt.number("lambda_max", a.lambda_max, {.min = 0.0, .max = 1.0});
  adapt.number("raise_rate_per_s", a.raise_rate_per_s, {.min = 0.0, .max = 10.0});
  adapt.number("lower_rate_per_s", a.lower_rate_per_s, {.min = 0.0, .max = 10.0});
  adapt.number("relax_rate_per_s", a.relax_rate_per_s, {.min = 0.0, .max = 10.0});
  adapt.number("stall_ratio", a.stall_ratio, {.min = 0.0, .max = 1.0});
  adapt.number("progress_cutoff_hz", a.progress_cutoff_hz, positive);
  adapt.integer("thin_inliers", a.thin_inliers, 0, 10000);

  TableReader flight = t.table("flight");
  FlightParams& f = p.flight;
  flight.number("takeoff_height_m", f.takeoff_height_m, positive);
  flight.number("min_height_m", f.min_height_m, positive);
  flight.number("climb_speed_mps", f.climb_speed_mps, positive);
  flight.number("descent_speed_mps", f.descent_speed_mps, positive);
  flight.number("takeoff_tolerance_m", f.takeoff_tolerance_m, positive);
  read_ms(flight, "takeoff_timeout_ms", f.takeoff_timeout_ns, 100.0, 600000.0);
  flight.number("touchdown_height_m", f.touchdown_height_m, positive);
  read_ms(flight, "unlock_ms", f.unlock_ns, 20.0, 5000.0);
  read_ms(flight, "arm_timeout_ms", f.arm_timeout_ns, 100.0, 3600000.0);

  TableReader failsafe = t.table("failsafe");
  FailsafeParams& s = p.failsafe;
  read_ms(failsafe, "pose_stale_ms", s.pose_stale_ns, 10.0, 1000.0);
  read_ms(failsafe, "pose_recover_ms", s.pose_recover_ns, 0.0, 10000.0);
  read_ms(failsafe, "vision_stale_ms", s.vision_stale_ns, 10.0, 10000.0);
  failsafe.integer("lost_inliers", s.lost_inliers, 0, 10000);
  failsafe.integer("recover_inliers", s.recover_inliers, 0, 10000);
  read_ms(failsafe, "vision_lost_ms", s.vision_lost_ns, 0.0, 10000.0);
  read_ms(failsafe, "vision_recover_ms", s.vision_recover_ns, 0.0, 10000.0);
  std::string action = s.vision_action == VisionLossAction::kGoalOnly ? "goal_only" : "hold";
  failsafe.choice("vision_action", action, {"goal_only", "hold"});
  s.vision_action = action == "hold" ? VisionLossAction::kHold : VisionLossAction::kGoalOnly;
  read_ms(failsafe, "vision_hold_timeout_ms", s.vision_hold_timeout_ns, 0.0, 3600000.0);
  failsafe.number("blind_descent_speed_mps", s.blind_descent_speed_mps, positive);
  failsafe.number("blind_descent_accel_mps2", s.blind_descent_accel_mps2, positive);
  read_ms(failsafe, "max_step_gap_ms", s.max_step_gap_ns, 1.0, 250.0);

  TableReader geofence = t.table("geofence");
  GeofenceParams& g = p.geofence;
  geofence.boolean("enabled", g.enabled);
  geofence.number("x_min_m", g.x_min_m);
  geofence.number("x_max_m", g.x_max_m);
  geofence.number("y_min_m", g.y_min_m);
  geofence.number("y_max_m", g.y_max_m);
  geofence.number("z_max_m", g.z_max_m, positive);
  geofence.number("margin_m", g.margin_m, non_negative);
  read_ms(geofence, "hover_ms", g.hover_ns, 0.0, 600000.0);

  // Cross-field rules: validate() names "sub_table.key"; the error goes to that table's key.
  struct Sub {
    std::string_view name;
    TableReader* reader;
  };
  const Sub subs[] = {{"vehicle", &vehicle},
                      {"velocity_pid", &velocity_pid},
                      {"vertical_velocity_pid", &vertical_velocity_pid},
                      {"altitude", &altitude},
                      {"position", &position},
                      {"goal", &goal},
                      {"shaping", &shaping},
                      {"lambda_adapt", &adapt},
                      {"flight", &flight},
                      {"failsafe", &failsafe},
                      {"geofence", &geofence}};
  if (const auto ok = validate(p); !ok) {
    const std::string& field = ok.error().field;
    const auto dot = field.find('.');
    bool routed = false;
    for (const Sub& sub : subs) {
      if (dot != std::string::npos && field.compare(0, dot, sub.name) == 0) {
        sub.reader->fail(field.substr(dot + 1), ok.error().message);
        routed = true;
      }
    }
    if (!routed) {
      t.fail(field, ok.error().message);
    }
  }
  for (const Sub& sub : subs) {
    t.adopt(sub.reader->finish());
  }
}

// The component tables, each read by its own function. A component adds its line here.
struct Component {
  std::string_view table;
  std::function<void(TableReader&, Config&)> read;
};

const std::vector<Component>& components() {
  static const std::vector<Component> list = {
      {"fbpf", [](TableReader& t, Config& c) { read_fbpf(t, c.fbpf); }},
      {"mocap", [](TableReader& t, Config& c) { read_mocap(t, c.mocap); }},
      {"radio", [](TableReader& t, Config& c) { read_radio(t, c.radio); }},
      {"camera", [](TableReader& t, Config& c) { read_camera(t, c.camera); }},
      {"vision", [](TableReader& t, Config& c) { read_vision(t, c.vision); }},
      {"camera_model", [](TableReader& t, Config& c) { read_camera_model(t, c.vision); }},
      {"control", [](TableReader& t, Config& c) { read_control(t, c.control); }},
  };
  return list;
}

}  // namespace

Expected<Config> parse_config(std::string_view text, std::string_view source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream message;
    message << source << ':' << e.source().begin.line << ':' << e.source().begin.column << ": "
            << e.description();
    return make_error(message.str());
  }
  Config config;
  for (const Component& component : components()) {
    const toml::node* node = root.get(component.table);
    if (node && !node->is_table()) {
      std::ostringstream message;
      message << source << ':' << node->source().begin.line << ": " << component.table
              << ": expected a table";
      return make_error(message.str(), std::string(component.table));
    }
    TableReader reader(node ? node->as_table() : nullptr, std::string(component.table),
                       std::string(source));
    component.read(reader, config);
    if (auto ok = reader.finish(); !ok) {
      return Unexpected(ok.error());
    }
  }
  for (const auto& [key, node] : root) {
    bool known = false;
    for (const Component& component : components()) {
      known = known || component.table == key.str();
    }
    if (!known) {
      std::ostringstream message;
      message << source << ':' << key.source().begin.line << ": " << key.str() << ": unknown table";
      return make_error(message.str(), std::string(key.str()));
    }
  }
  return config;
}

Expected<Config> load_config(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    return make_error(path.string() + ": cannot read configuration file");
  }
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) {
    return make_error(path.string() + ": error while reading configuration file");
  }
  return parse_config(text.str(), path.string());
}

}  // namespace fbpf::config
