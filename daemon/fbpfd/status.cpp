// fbpfd's status and telemetry objects (docs/command-protocol.md): built on the command thread
// from the cells the RT threads publish and the log thread's device records.
#include <cmath>

#include "core/common/units.hpp"
#include "core/control/failsafe_monitors.hpp"
#include "daemon/fbpfd/daemon_state.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::daemon {

namespace {

namespace platform = drivers::platform;
using nlohmann::json;

double ms(std::int64_t ns) {
  return static_cast<double>(ns) / 1e6;
}

// Rounded for people and for the wire (telemetry at 100 Hz should not carry 17 digits).
double r3(double v) {
  return std::isfinite(v) ? std::round(v * 1000.0) / 1000.0 : 0.0;
}

json vec(const double* v, int n) {
  json a = json::array();
  for (int i = 0; i < n; ++i) {
    a.push_back(r3(v[i]));
  }
  return a;
}

json thread_object(const platform::ThreadReport& t) {
  json o = {{"name", t.name},
            {"policy", t.policy == 1 ? "SCHED_FIFO" : "SCHED_OTHER"},
            {"priority", t.priority},
            {"requested_priority", t.requested_priority},
            {"cpu", t.pinned ? t.requested_cpu : -1},
            {"requested_cpu", t.requested_cpu},
            {"realtime", t.realtime()}};
  const bool fell_back =
      (t.requested_priority > 0 && !t.realtime()) || (t.requested_cpu >= 0 && !t.pinned);
  o["fallback"] = fell_back ? json(t.describe()) : json(nullptr);
  return o;
}

json histogram_object(const core::rt::LatencyHistogram& h) {
  const core::rt::LatencySummary s = h.summary();
  return {{"count", s.count},
          {"p50_us", r3(static_cast<double>(s.p50_ns) / 1e3)},
          {"p99_us", r3(static_cast<double>(s.p99_ns) / 1e3)},
          {"max_us", r3(static_cast<double>(s.max_ns) / 1e3)}};
}

json device_object(const platform::DeviceStatus& s, const DeviceSlot& slot) {
  json o = {{"kind", platform::to_string(s.kind)},   {"uri", slot.uri},
            {"state", platform::to_string(s.state)}, {"items", s.counters.items},
            {"errors", s.counters.errors},           {"drops", s.counters.drops},
            {"timeouts", s.counters.timeouts},       {"reopens", s.counters.reopens},
            {"open_attempts", slot.attempts}};
  if (s.has_error) {
    o["last_error"] = std::string(s.error_text());
  } else if (!slot.last_error.empty()) {
    o["last_error"] = slot.last_error;
  } else {
    o["last_error"] = nullptr;
  }
  return o;
}

// A device not open yet: waiting, with its last open error.
platform::DeviceStatus waiting(platform::DeviceKind kind, const DeviceSlot& slot) {
  platform::DeviceStatus s;
  s.kind = kind;
  s.state = platform::DeviceState::kWaiting;
  s.set_uri(slot.uri);
  if (!slot.last_error.empty()) {
    s.set_error(0, slot.last_error);
  }
  return s;
}

json navigation_object(const NavigationRecord& n, std::int64_t now) {
  if (!n.started) {
    return nullptr;
  }
  const std::int64_t end = n.active ? now : n.end_ns;
  return {{"active", n.active},
          {"goal", vec(n.goal_xy_m, 2)},
          {"reached", n.reached},
          {"localized", n.localized},
          {"time_s", r3(static_cast<double>(end - n.start_ns) / 1e9)},
          {"path_m", r3(n.path_m)},
          {"frames", n.frames},
          {"min_inliers", n.min_inliers},
          {"lost_frames", n.lost_frames},
          {"end", n.active ? "" : n.end}};
}

// One line for people: what the daemon is doing ("navigating to (3.5, 1.5), 94 inliers").
std::string summary_line(const ControlSnapshot& s) {
  char text[160];
  const auto state = s.state;
  if (state == control::FlightState::kNavigating) {
    std::snprintf(text, sizeof text, "navigating to (%.2f, %.2f), %d inliers",
                  s.navigation.goal_xy_m[0], s.navigation.goal_xy_m[1], s.inliers);
  } else if (control::airborne(state)) {
    std::snprintf(text, sizeof text, "%s at (%.2f, %.2f, %.2f)", control::to_string(state),
                  s.position_m[0], s.position_m[1], s.position_m[2]);
  } else {
    std::snprintf(text, sizeof text, "%s", control::to_string(state));
  }
  return text;
}

}  // namespace

json failsafe_list(std::uint32_t bits) {
  json list = json::array();
  for (std::size_t i = 0; i < control::kFailsafeCount; ++i) {
    const auto f = static_cast<control::Failsafe>(i);
    if ((bits & control::failsafe_bit(f)) != 0) {
      list.push_back(control::to_string(f));
    }
  }
  return list;
}

// pm.state's names (the firmware's PMStates).
const char* pm_state_name(std::int8_t state) {
  switch (state) {
    case control::kPmBattery:
      return "battery";
    case control::kPmCharging:
      return "charging";
    case control::kPmCharged:
      return "charged";
    case control::kPmLowPower:
      return "low_power";
    case control::kPmShutDown:
      return "shutdown";
    default:
      return "unknown";
  }
}

json telemetry_object(const ControlSnapshot& s) {
  json o = {{"t_s", r3(static_cast<double>(s.t_ns) / 1e9)},
            {"state", control::to_string(s.state)},
            {"sub_state", control::to_string(s.sub_state)},
            {"failsafes", failsafe_list(s.failsafes)},
            {"pose_valid", s.pose_valid},
            {"position", vec(s.position_m, 3)},
            {"velocity", vec(s.velocity_mps, 3)},
            {"yaw_deg", r3(s.yaw_rad * core::kRadToDeg)},
            {"inliers", s.inliers},
            {"lambda", r3(s.lambda)},
            {"v_g", vec(s.goal_velocity_mps, 2)},
            {"v_bar", vec(s.blended, 2)},
            {"goal_distance_m", r3(s.goal_distance_m)},
            {"thrust", s.thrust}};
  if (s.setpoint_kind == control::SetpointKind::kVelocityWorld) {
    o["velocity_cmd"] = vec(s.velocity_cmd_mps, 3);
  } else {
    o["roll_deg"] = r3(s.roll_rad * core::kRadToDeg);
    o["pitch_deg"] = r3(s.pitch_rad * core::kRadToDeg);
  }
  // The vehicle's own report over the CRTP log (null until its first packet).
  o["battery"] = s.battery_valid ? json{{"v", r3(s.battery_v)},
                                        {"state", pm_state_name(s.pm_state)},
                                        {"age_ms", r3(ms(s.battery_age_ns))}}
                                 : json(nullptr);
  o["estimate_error"] = s.estimate_valid
                            ? json{{"position_m", r3(s.estimate_error_m)},
                                   {"yaw_deg", r3(s.estimate_yaw_error_rad * core::kRadToDeg)},
                                   {"age_ms", r3(ms(s.estimate_age_ns))}}
                            : json(nullptr);
  return o;
}

json status_object(const DaemonCore& d, bool command_stats) {
  const std::int64_t now = platform::now_ns();
  ControlSnapshot s;
  const bool stepped = d.snapshot.read(s) != 0;
  json o;
  o["summary"] = stepped ? summary_line(s) : "starting";
  o["config"] = d.config_path.string();
  o["uptime_s"] = r3(static_cast<double>(now - d.started_ns) / 1e9);
  o["state"] = control::to_string(s.state);
  o["sub_state"] = control::to_string(s.sub_state);
  o["failsafes"] = failsafe_list(s.failsafes);
  o["navigation"] = navigation_object(s.navigation, now);
  o["flight"] = telemetry_object(s);
  o["flight"]["pose_age_ms"] = s.pose_valid ? json(r3(ms(s.pose_age_ns))) : json(nullptr);
  o["flight"]["vision_age_ms"] = s.vision_valid ? json(r3(ms(s.vision_age_ns))) : json(nullptr);

  json threads = json::array();
  {
    const std::scoped_lock lock(d.devices_mutex);
    for (const platform::ThreadReport& t : d.threads) {
      threads.push_back(thread_object(t));
    }
    for (const platform::ThreadReport& t : d.device_threads) {
      threads.push_back(thread_object(t));
    }
  }
  o["threads"] = threads;
  o["memory_lock"] = {{"locked", d.memory.locked()},
                      {"requested", d.memory_lock_requested},
                      {"detail", d.memory_lock_requested ? d.memory.describe()
                                                         : "off ([daemon] "
                                                           "lock_memory)"}};

  json devices = json::array();
  Rates rates;
  FlightLogStatus flight_log;
  {
    const std::scoped_lock lock(d.devices_mutex);
    rates = d.rates;
    flight_log = d.flight_log_status;
    devices.push_back(device_object(
        d.radio_slot.opened ? drivers::radio::device_status(d.radio->status(), d.radio_uri)
                            : waiting(platform::DeviceKind::kRadio, d.radio_slot),
        d.radio_slot));
    devices.push_back(device_object(
        d.mocap_slot.opened
            ? drivers::mocap::natnet::device_status(d.mocap->client(), d.mocap_uri, now,
                                                    d.config.control.failsafe.pose_stale_ns)
            : waiting(platform::DeviceKind::kMocap, d.mocap_slot),
        d.mocap_slot));
    devices.push_back(device_object(
        d.camera_slot.opened
            ? drivers::camera::device_status(*d.camera, d.capture->last_status(), d.camera_uri, now)
            : waiting(platform::DeviceKind::kCamera, d.camera_slot),
        d.camera_slot));
  }
  o["devices"] = devices;
  o["flight_log"] = flight_log_object(flight_log);
  o["rates"] = {{"control_hz", r3(rates.control_hz)},     {"vision_hz", r3(rates.vision_hz)},
                {"camera_hz", r3(rates.camera_hz)},       {"mocap_hz", r3(rates.mocap_hz)},
                {"setpoints_hz", r3(rates.setpoints_hz)}, {"poses_hz", r3(rates.poses_hz)}};

  if (drivers::radio::RadioWorker* radio = d.radio_ptr.load(std::memory_order_acquire)) {
    const drivers::radio::LinkStatus l = radio->status();
    // Over UDP nothing is acked: no quality, no ack rate (null), and "acks" says why.
    const bool acks = l.counters.has_acks;
    o["link"] = {{"connected", l.counters.connected},
                 {"acks", acks},
                 {"quality_pct", acks ? json(r3(l.counters.link_quality_pct)) : json(nullptr)},
                 {"ack_rate", acks ? json(r3(l.counters.ack_rate)) : json(nullptr)},
                 {"last_error", drivers::radio::to_string(l.last_error)},
                 {"setpoints_sent", l.setpoints_sent},
                 {"setpoints_overwritten", l.setpoints_overwritten},
                 {"setpoints_superseded", l.setpoints_superseded},
                 {"setpoints_dropped", l.setpoints_dropped},
                 {"poses_sent", l.poses_sent},
                 {"poses_overwritten", l.poses_overwritten},
                 {"poses_dropped", l.poses_dropped},
                 {"setpoint_age_ms", r3(ms(l.setpoint_age_ns))},
                 {"silent_ms", l.alive_ns != 0 ? json(r3(ms(now - l.alive_ns))) : json(nullptr)}};
  } else {
    o["link"] = nullptr;
  }
  o["vehicle"] = vehicle_status(d);
  const platform::LoopStats loop = d.control_loop.stats();
  o["control"] = {{"cycles", loop.cycles},
                  {"overruns", loop.overruns},
                  {"skipped_periods", loop.skipped_periods},
                  {"wake_latency", histogram_object(d.control_loop.wake_latency())},
                  {"step", histogram_object(d.step_time)},
                  {"commands", s.commands},
                  {"events_dropped", s.events_dropped + s.step_events_dropped}};
  if (command_stats) {  // the command thread's own counters
    o["telemetry"] = d.telemetry ? json{{"udp", d.telemetry->destination()},
                                        {"sent", d.telemetry->sent()},
                                        {"errors", d.telemetry->errors()}}
                                 : json(nullptr);
  }
  o["vision"] = {{"frames", d.vision_frames.load()},
                 {"rejected", d.vision_rejected.load()},
                 {"inliers", s.inliers},
                 {"process", histogram_object(d.vision_process)}};
  if (!command_stats) {
    return o;
  }
  const CommandServerStats c = d.server->stats();
  o["command"] = {{"socket", d.server->options().socket_path.string()},
                  {"group", d.server->options().group},
                  {"group_resolved", d.server->group_resolved()},
                  {"clients", c.clients},
                  {"watchers", c.watchers},
                  {"requests", c.requests},
                  {"bad_requests", c.bad_requests},
                  {"forbidden", c.forbidden},
                  {"lines_too_long", c.lines_too_long},
                  {"refused_too_many", c.refused_too_many},
                  {"closed_idle", c.closed_idle},
                  {"telemetry_dropped", c.telemetry_dropped}};
  return o;
}

// The flight log's counters (flight_log.hpp); "dir": null when it is off.
json flight_log_object(const FlightLogStatus& s) {
  return {{"dir", s.dir.empty() ? json(nullptr) : json(s.dir)},
          {"recording", s.recording},
          {"file", s.file.empty() ? json(nullptr) : json(s.file)},
          {"flights", s.flights},
          {"messages", s.messages},
          {"bytes", s.bytes},
          {"samples_dropped", s.samples_dropped},
          {"commands_dropped", s.commands_dropped},
          {"error", s.error.empty() ? json(nullptr) : json(s.error)}};
}

}  // namespace fbpf::daemon
