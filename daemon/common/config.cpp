#include "daemon/common/config.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sched.h>

#include "core/common/units.hpp"
#include "daemon/common/toml_reader.hpp"
#include "drivers/platform/read_file.hpp"

namespace fbpf::config {

namespace {

// Marks a coefficient the file does not give.
constexpr double kNoValue = -1e300;

// An integer into a field of type Int: a value the type cannot hold is a type error (the
// component's validate() checks the range).
template <class Int>
void read_int(TableReader& t, std::string_view key, Int& out) {
  std::int64_t value = static_cast<std::int64_t>(out);
  t.integer(key, value, static_cast<std::int64_t>(std::numeric_limits<Int>::min()),
            std::numeric_limits<Int>::max() > std::numeric_limits<std::int64_t>::max()
                ? std::numeric_limits<std::int64_t>::max()
                : static_cast<std::int64_t>(std::numeric_limits<Int>::max()));
  out = static_cast<Int>(value);
}

// Reads each (key, field) pair as a number (absent keys keep the field's value).
void read_numbers(TableReader& t,
                  std::initializer_list<std::pair<std::string_view, double*>> fields) {
  for (const auto& [key, out] : fields) {
    t.number(key, *out);
  }
}

// The tables of components with a validate() of their own read types only: validate() is the
// one range check, and TableReader::check() reports its failure at the key's line.
void read_fbpf(TableReader& t, core::pf::FieldParams& p) {
  using core::kDegToRad;
  t.number("lambda", p.lambda);
  double theta_cs_deg = p.theta_cs_hat_rad / kDegToRad;
  t.number("theta_cs_deg", theta_cs_deg);
  p.theta_cs_hat_rad = theta_cs_deg * kDegToRad;
  t.number("r_px", p.r_px);
  t.number("s_px", p.s_px);
  std::vector<double> pc;
  t.numbers("pc_px", pc, 2);
  if (pc.size() == 2) {
    p.pc_px = core::pf::Vec2(pc[0], pc[1]);
  }
  t.number("repulsive_weight", p.repulsive_weight);
  t.check(core::pf::validate(p));
}

void read_mocap(TableReader& t, drivers::mocap::natnet::NatNetOptions& o, std::string& uri) {
  using core::kNsPerMs;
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
  // Ranges: validate(NatNetOptions). Durations in ms.
  auto milliseconds = [&](std::string_view key, std::int64_t& ns) {
    std::int64_t ms = ns / kNsPerMs;
    t.integer(key, ms, std::numeric_limits<std::int64_t>::min() / kNsPerMs,
              std::numeric_limits<std::int64_t>::max() / kNsPerMs);
    ns = ms * kNsPerMs;
  };
  milliseconds("server_info_timeout_ms", o.server_info_timeout_ns);
  read_int(t, "server_info_attempts", o.server_info_attempts);
  milliseconds("keepalive_period_ms", o.keepalive_period_ns);
  milliseconds("echo_period_ms", o.echo_period_ns);
  milliseconds("malformed_log_interval_ms", o.malformed_log_interval_ns);
  read_int(t, "receive_buffer_bytes", o.receive_buffer_bytes);
  read_int(t, "max_rigid_bodies", o.capacity.rigid_bodies);
  read_int(t, "max_markers", o.capacity.markers);
  read_int(t, "max_model_rigid_bodies", o.model_capacity.rigid_bodies);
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
  t.integer("max_setpoint_age_ms", r.max_setpoint_age_ms, 1, 450);
  t.boolean("telemetry", r.telemetry);
  t.integer("log_period_ms", r.log_period_ms, 10, 2550);
  t.string("toc_cache_dir", r.toc_cache_dir);
  t.integer("estimator", r.estimator, -1, 3);
  t.number("ext_pos_std_dev_m", r.ext_pos_std_dev_m, {.min = 0.0, .max = 1.0});
  t.number("ext_quat_std_dev_rad", r.ext_quat_std_dev_rad, {.min = 0.0, .max = 1.0});
}

void read_camera(TableReader& t, drivers::camera::Options& o) {
  namespace cam = drivers::camera;
  t.string("uri", o.uri);
  if (auto uri = cam::parse_uri(o.uri); !uri) t.fail("uri", uri.error().message);
  read_int(t, "width_px", o.width_px);
  read_int(t, "height_px", o.height_px);
  std::string text = cam::to_string(o.format);
  t.choice("format", text, {"auto", "yuyv", "grey", "mjpeg"});
  if (auto f = cam::parse_format_choice(text)) o.format = *f;
  text = cam::field_option_name(o.field);
  t.choice("field", text, {"frame", "top", "bottom", "alternate"});
  if (auto f = cam::parse_field_option(text)) o.field = *f;
  read_int(t, "input", o.input);
  text = cam::to_string(o.standard);
  t.choice("standard", text, {"none", "ntsc", "pal"});
  if (auto s = cam::parse_standard(text)) o.standard = *s;
  read_int(t, "buffers", o.buffers);
  read_int(t, "pool_slots", o.pool_slots);
  read_int(t, "reopen_min_ms", o.reopen_min_ms);
  read_int(t, "reopen_max_ms", o.reopen_max_ms);
  t.number("rate_hz", o.rate_hz);
  t.boolean("loop", o.loop);
  read_int(t, "timeout_ms", o.timeout_ms);
  t.check(cam::validate(o));
}

// An enumeration from its configuration name; `names[i]` names the value Enum(i).
template <class Enum, std::size_t N>
void read_enum(TableReader& t, std::string_view key, Enum& out,
               const std::array<const char*, N>& name_table) {
  const std::vector<std::string_view> names(name_table.begin(), name_table.end());
  std::string value(names[static_cast<std::size_t>(out)]);
  t.choice(key, value, names);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == value) out = static_cast<Enum>(i);
  }
}

void read_vision(TableReader& t, VisionConfig& v) {
  using namespace core::vision;
  TrackerConfig& c = v.tracker;
  read_int(t, "max_features", c.max_features);
  read_numbers(t, {{"quality_level", &c.quality_level},
                   {"min_eigen_floor", &c.min_eigen_floor},
                   {"min_distance_px", &c.min_distance_px}});
  read_enum(t, "selection", c.selection, kFeatureSelectionNames);
  read_int(t, "grid_cols", c.grid_cols);
  read_int(t, "grid_rows", c.grid_rows);
  read_enum(t, "policy", c.policy, kFeaturePolicyNames);
  read_int(t, "refresh_every_frames", c.refresh_every_frames);
  read_int(t, "persistent_min_tracks", c.persistent_min_tracks);
  read_int(t, "lk_window_px", c.lk_window_px);
  read_int(t, "lk_levels", c.lk_levels);
  read_int(t, "lk_max_iterations", c.lk_max_iterations);
  read_numbers(t, {{"lk_epsilon_px", &c.lk_epsilon_px},
                   {"lk_min_eigen", &c.lk_min_eigen},
                   {"fb_max_error_px", &c.fb_max_error_px}});
  read_enum(t, "model", c.model, kInlierModelNames);
  read_enum(t, "homography_solver", c.homography_solver, kHomographySolverNames);
  read_numbers(t, {{"homography_threshold_px", &c.homography_threshold_px},
                   {"fundamental_threshold_px", &c.fundamental_threshold_px},
                   {"ransac_confidence", &c.ransac_confidence}});
  read_int(t, "ransac_max_iterations", c.ransac_max_iterations);
  t.number("auto_homography_ratio", c.auto_homography_ratio);
  // The seed is any non-negative TOML integer (TOML has no unsigned type).
  std::int64_t seed = static_cast<std::int64_t>(c.ransac_seed);
  t.integer("ransac_seed", seed, 0);
  c.ransac_seed = static_cast<std::uint64_t>(seed);
  const char* parity = parity_name(c.field);
  std::string field = parity != nullptr ? parity : "none";
  t.choice("field", field, {"none", "even", "odd"});
  if (auto f = parse_parity(field)) c.field = *f;
  t.string("calibration", v.calibration_file);
  t.check(validate(c));
}

// [localization]: the one "localization lost" rule; the tracker and the controller's vision
// failsafe get it from here (their tables do not set it).
void read_localization(TableReader& t, Config& c) {
  core::vision::LocalizationRule& r = c.localization;
  read_int(t, "min_inliers", r.min_inliers);
  read_int(t, "frames", r.frames);
  t.check(validate(r));
  c.vision.tracker.localization = r;
  c.control.failsafe.localization = r;
}

void read_camera_model(TableReader& t, VisionConfig& v) {
  using namespace core::vision;
  if (!t.present()) return;
  CameraParams p;
  read_enum(t, "model", p.lens, kLensModelNames);
  read_int(t, "width_px", p.width_px);
  read_int(t, "height_px", p.height_px);
  t.number("fx_px", p.fx_px);
  t.number("fy_px", p.fy_px);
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
  t.check(validate(p));
  v.camera = p;
}

// [control]: the flight controller (core/control/params.hpp). Durations in ms, angles in deg;
// validate() checks every range (in the file's units) and the rules across fields.
void read_ms(TableReader& t, std::string_view key, std::int64_t& out_ns) {
  using core::kNsPerMs;
  // Beyond a year a duration means nothing here; the bound keeps ms → ns inside int64.
  constexpr double kLongestMs = 365.0 * 24 * 3600 * 1000;
  double ms = static_cast<double>(out_ns) / static_cast<double>(kNsPerMs);
  t.number(key, ms, {.min = -kLongestMs, .max = kLongestMs});
  out_ns = static_cast<std::int64_t>(std::llround(ms * static_cast<double>(kNsPerMs)));
}

void read_pid(TableReader& t, core::control::PidParams& p) {
  read_numbers(t, {{"kp", &p.kp},
                   {"ki", &p.ki},
                   {"kd", &p.kd},
                   {"integral_limit", &p.integral_limit},
                   {"output_limit", &p.output_limit},
                   {"integral_band", &p.integral_band},
                   {"derivative_cutoff_hz", &p.derivative_cutoff_hz}});
}

void read_control(TableReader& t, core::control::ControlParams& p) {
  using namespace core::control;
  using core::kDegToRad;
  std::string mode = p.output_mode == OutputMode::kRpyt ? "rpyt" : "velocity_world";
  t.choice("output_mode", mode, {"rpyt", "velocity_world"});
  p.output_mode = mode == "rpyt" ? OutputMode::kRpyt : OutputMode::kVelocityWorld;

  TableReader vehicle = t.table("vehicle");
  VehicleParams& v = p.vehicle;
  read_numbers(vehicle, {{"mass_kg", &v.mass_kg},
                         {"max_thrust_n", &v.max_thrust_n},
                         {"hover_thrust", &v.hover_thrust},
                         {"thrust_min", &v.thrust_min},
                         {"thrust_max", &v.thrust_max}});
  double tilt_deg = v.max_tilt_rad / kDegToRad;
  vehicle.number("max_tilt_deg", tilt_deg);
  v.max_tilt_rad = tilt_deg * kDegToRad;
  vehicle.number("yaw_kp", v.yaw_kp_per_s);
  double yaw_rate_dps = v.max_yaw_rate_rad_s / kDegToRad;
  vehicle.number("max_yaw_rate_dps", yaw_rate_dps);
  v.max_yaw_rate_rad_s = yaw_rate_dps * kDegToRad;

  TableReader velocity_pid = t.table("velocity_pid");
  read_pid(velocity_pid, p.velocity_pid);
  TableReader vertical_velocity_pid = t.table("vertical_velocity_pid");
  read_pid(vertical_velocity_pid, p.vertical_velocity_pid);

  TableReader altitude = t.table("altitude");
  altitude.number("kp", p.altitude.kp_per_s);
  altitude.number("max_speed_mps", p.altitude.max_speed_mps);
  TableReader position = t.table("position");
  position.number("kp", p.position.kp_per_s);
  position.number("max_speed_mps", p.position.max_speed_mps);

  TableReader goal = t.table("goal");
  read_numbers(goal, {{"cruise_speed_mps", &p.goal.cruise_speed_mps},
                      {"slowdown_radius_m", &p.goal.slowdown_radius_m},
                      {"min_speed_mps", &p.goal.min_speed_mps},
                      {"goal_radius_m", &p.goal.goal_radius_m}});

  TableReader shaping = t.table("shaping");
  shaping.number("feature_cutoff_hz", p.shaping.feature_cutoff_hz);
  shaping.number("velocity_cutoff_hz", p.shaping.velocity_cutoff_hz);

  TableReader adapt = t.table("lambda_adapt");
  LambdaAdaptParams& a = p.shaping.lambda_adapt;
  adapt.boolean("enabled", a.enabled);
  read_numbers(adapt, {{"lambda_min", &a.lambda_min},
                       {"lambda_max", &a.lambda_max},
                       {"raise_rate_per_s", &a.raise_rate_per_s},
                       {"lower_rate_per_s", &a.lower_rate_per_s},
                       {"relax_rate_per_s", &a.relax_rate_per_s},
                       {"stall_ratio", &a.stall_ratio},
                       {"progress_cutoff_hz", &a.progress_cutoff_hz}});
  adapt.integer("thin_inliers", a.thin_inliers);

  TableReader flight = t.table("flight");
  FlightParams& f = p.flight;
  read_numbers(flight, {{"takeoff_height_m", &f.takeoff_height_m},
                        {"min_height_m", &f.min_height_m},
                        {"climb_speed_mps", &f.climb_speed_mps},
                        {"descent_speed_mps", &f.descent_speed_mps},
                        {"takeoff_tolerance_m", &f.takeoff_tolerance_m}});
  read_ms(flight, "takeoff_timeout_ms", f.takeoff_timeout_ns);
  flight.number("touchdown_height_m", f.touchdown_height_m);
  read_ms(flight, "touchdown_settle_ms", f.touchdown_settle_ns);
  read_ms(flight, "land_timeout_ms", f.land_timeout_ns);
  read_ms(flight, "unlock_ms", f.unlock_ns);
  read_ms(flight, "arm_timeout_ms", f.arm_timeout_ns);

  TableReader failsafe = t.table("failsafe");
  FailsafeParams& s = p.failsafe;
  read_ms(failsafe, "pose_stale_ms", s.pose_stale_ns);
  read_ms(failsafe, "pose_recover_ms", s.pose_recover_ns);
  read_ms(failsafe, "vision_stale_ms", s.vision_stale_ns);
  failsafe.integer("recover_inliers", s.recover_inliers);
  read_ms(failsafe, "vision_recover_ms", s.vision_recover_ns);
  std::string action = s.vision_action == VisionLossAction::kGoalOnly ? "goal_only" : "hold";
  failsafe.choice("vision_action", action, {"goal_only", "hold"});
  s.vision_action = action == "hold" ? VisionLossAction::kHold : VisionLossAction::kGoalOnly;
  read_ms(failsafe, "vision_hold_timeout_ms", s.vision_hold_timeout_ns);
  failsafe.number("blind_descent_speed_mps", s.blind_descent_speed_mps);
  failsafe.number("blind_descent_accel_mps2", s.blind_descent_accel_mps2);
  read_ms(failsafe, "max_step_gap_ms", s.max_step_gap_ns);
  failsafe.boolean("battery_land", s.battery_land);
  failsafe.number("min_takeoff_voltage_v", s.min_takeoff_voltage_v);
  read_ms(failsafe, "battery_stale_ms", s.battery_stale_ns);
  read_ms(failsafe, "link_lost_ms", s.link_lost_ns);

  TableReader geofence = t.table("geofence");
  GeofenceParams& g = p.geofence;
  geofence.boolean("enabled", g.enabled);
  read_numbers(geofence, {{"x_min_m", &g.x_min_m},
                          {"x_max_m", &g.x_max_m},
                          {"y_min_m", &g.y_min_m},
                          {"y_max_m", &g.y_max_m},
                          {"z_max_m", &g.z_max_m},
                          {"margin_m", &g.margin_m}});
  read_ms(geofence, "hover_ms", g.hover_ns);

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
    const Error& e = ok.error();
    const auto dot = e.field.find('.');
    bool routed = false;
    for (const Sub& sub : subs) {
      if (dot != std::string::npos && e.field.compare(0, dot, sub.name) == 0) {
        // "sub.key: ..." → the sub-table's "key: ...".
        const std::string key = e.field.substr(dot + 1);
        const std::string message =
            e.message.starts_with(e.field) ? key + e.message.substr(e.field.size()) : e.message;
        sub.reader->check(make_error(message, key));
        routed = true;
      }
    }
    if (!routed) {
      t.check(ok);
    }
  }
  for (const Sub& sub : subs) {
    t.adopt(sub.reader->finish());
  }
}

// [daemon.NAME]: one thread's priority and CPU.
// ThreadOptions has no validate(): the reader's ranges are the one check.
void read_thread(TableReader& t, drivers::platform::ThreadOptions& o) {
  std::int64_t priority = o.fifo_priority;
  t.integer("priority", priority, 0, 99);
  o.fifo_priority = static_cast<int>(priority);
  std::int64_t cpu = o.cpu;
  t.integer("cpu", cpu, -1, CPU_SETSIZE - 1);
  o.cpu = static_cast<int>(cpu);
}

void read_daemon(TableReader& t, DaemonConfig& d) {
  t.string("socket", d.socket);
  if (d.socket.empty()) {
    t.fail("socket", "must not be empty");
  }
  t.string("group", d.group);
  t.integer("max_clients", d.max_clients, 1, 1024);
  t.integer("idle_timeout_ms", d.idle_timeout_ms, 100, 86'400'000);
  t.boolean("lock_memory", d.lock_memory);
  t.integer("land_timeout_ms", d.land_timeout_ms, 1'000, 600'000);
  t.integer("reopen_min_ms", d.reopen_min_ms, 10, 60'000);
  t.integer("reopen_max_ms", d.reopen_max_ms, 10, 600'000);
  if (d.reopen_max_ms < d.reopen_min_ms) {
    t.fail("reopen_max_ms", "must be >= reopen_min_ms");
  }
  t.string("log_dir", d.log_dir);
  if (d.log_dir.empty()) {
    t.fail("log_dir", "must not be empty (\"off\" writes no flight log)");
  }
  const std::pair<std::string_view, drivers::platform::ThreadOptions*> threads[] = {
      {"capture", &d.capture}, {"vision", &d.vision}, {"control", &d.control},
      {"radio", &d.radio},     {"mocap", &d.mocap},   {"command", &d.command},
      {"log", &d.log}};
  for (const auto& [name, options] : threads) {
    TableReader sub = t.table(name);
    read_thread(sub, *options);
    t.adopt(sub.finish());
  }
}

void read_telemetry(TableReader& t, TelemetryConfig& c) {
  t.string("udp", c.udp);
  t.number("rate_hz", c.rate_hz, {.min = 0.0, .max = 100.0, .min_open = true});
  if (c.udp.empty()) {
    return;
  }
  // An explicit IPv4 address and port: the datagrams go exactly there, never to a name.
  const std::size_t colon = c.udp.rfind(':');
  in_addr address{};
  const std::string host = colon == std::string::npos ? c.udp : c.udp.substr(0, colon);
  const std::string port = colon == std::string::npos ? "" : c.udp.substr(colon + 1);
  char* end = nullptr;
  const long number = port.empty() ? 0 : std::strtol(port.c_str(), &end, 10);
  if (::inet_pton(AF_INET, host.c_str(), &address) != 1 || port.empty() || *end != '\0' ||
      number < 1 || number > 65535) {
    t.fail("udp", "\"" + c.udp + "\" is not IPV4:PORT (e.g. \"127.0.0.1:9870\")");
    return;
  }
  c.host = host;
  c.port = static_cast<std::uint16_t>(number);
}

// The component tables, each read by its own function. A component adds its line here.
struct Component {
  std::string_view table;
  std::function<void(TableReader&, Config&)> read;
};

const std::vector<Component>& components() {
  static const std::vector<Component> list = {
      {"localization", read_localization},  // first: [vision] and [control] check against it
      {"fbpf", [](TableReader& t, Config& c) { read_fbpf(t, c.fbpf); }},
      {"mocap", [](TableReader& t, Config& c) { read_mocap(t, c.mocap, c.mocap_uri); }},
      {"radio", [](TableReader& t, Config& c) { read_radio(t, c.radio); }},
      {"camera", [](TableReader& t, Config& c) { read_camera(t, c.camera); }},
      {"vision", [](TableReader& t, Config& c) { read_vision(t, c.vision); }},
      {"camera_model", [](TableReader& t, Config& c) { read_camera_model(t, c.vision); }},
      {"control", [](TableReader& t, Config& c) { read_control(t, c.control); }},
      {"daemon", [](TableReader& t, Config& c) { read_daemon(t, c.daemon); }},
      {"telemetry", [](TableReader& t, Config& c) { read_telemetry(t, c.telemetry); }},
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
  auto text = drivers::platform::read_file(path, kMaxTextFileBytes);
  if (!text) {
    return Unexpected(text.error());
  }
  auto config = parse_config(*text, path.string());
  if (!config) {
    return config;
  }
  // Files the configuration names are found beside it when their paths are relative: the
  // calibration, and the camera's clip, image folder or sim:// socket (a v4l2:// device is a
  // device node, left as written).
  const auto beside = [&](const std::string& file) {
    return (path.parent_path() / file).lexically_normal().string();
  };
  std::string& calibration = config->vision.calibration_file;
  if (!calibration.empty() && std::filesystem::path(calibration).is_relative()) {
    calibration = beside(calibration);
  }
  if (auto uri = drivers::camera::parse_uri(config->camera.uri);
      uri && (uri->scheme == "file" || uri->scheme == "images" || uri->scheme == "sim") &&
      std::filesystem::path(uri->path).is_relative()) {
    config->camera.uri =
        uri->scheme + "://" + beside(uri->path) + (uri->query.empty() ? "" : "?" + uri->query);
  }
  return config;
}

}  // namespace fbpf::config
