// fbpfd's command thread (daemon/fbpfd/daemon_state.hpp): serves the socket, turns flight
// requests into control commands and answers each when the control thread accepted or rejected
// it, logs the controller's events, streams telemetry to watchers, and keeps the in-flight
// tuning (`get`, `set`). A normal thread: it allocates and logs; it never waits on the control
// thread (the rings and the snapshot cell are lock-free).
#include <cmath>
#include <filesystem>
#include <sstream>

#include <spdlog/spdlog.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/proto/command/command.hpp"
#include "daemon/fbpfd/daemon_state.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::daemon {

namespace {

namespace command = core::proto::command;
using command::CommandKind;
using command::ErrorCode;

constexpr int kPollMs = 5;
// A flight command the control thread has not answered in this time gets an error reply: it
// steps at 100 Hz and answers at its next step, unless the daemon is shutting down.
constexpr std::int64_t kAnswerTimeoutNs = core::kNsPerS;

control::CommandKind control_kind(CommandKind kind) {
  switch (kind) {
    case CommandKind::kTakeOff:
      return control::CommandKind::kTakeOff;
    case CommandKind::kGoTo:
      return control::CommandKind::kGoTo;
    case CommandKind::kHold:
      return control::CommandKind::kHold;
    case CommandKind::kLand:
      return control::CommandKind::kLand;
    case CommandKind::kStop:
      return control::CommandKind::kStop;
    default:
      return control::CommandKind::kNone;
  }
}

// To the flight log (flight_log.hpp), with the peer; newest dropped and counted when full.
void log_command(DaemonCore& d, OperatorCommand& c, const Peer& peer) {
  if (!d.flight_log_on) {
    return;
  }
  c.t_ns = drivers::platform::now_ns();
  c.uid = peer.uid;
  c.pid = peer.pid;
  if (!d.operator_commands.try_push(c)) {
    d.operator_commands_dropped.add();
  }
}

std::optional<std::string> flight_command(DaemonCore& d, const command::Request& r,
                                          const Peer& peer, ClientId client) {
  control::Command c;
  c.kind = control_kind(r.kind);
  if (++d.next_command_id == 0) {
    ++d.next_command_id;  // 0 is the control thread's own (shutdown) commands
  }
  c.id = d.next_command_id;
  if (r.kind == CommandKind::kTakeOff && r.height_m) {
    c.height_m = *r.height_m;
  }
  if (r.kind == CommandKind::kGoTo) {
    c.goal_xy_m = {r.x_m, r.y_m};
    if (r.z_m) {
      c.z_m = *r.z_m;
    }
  }
  if (d.land_requested.load(std::memory_order_acquire)) {
    return command::encode_error(r.id, ErrorCode::kUnavailable,
                                 "fbpfd is shutting down: landing, then motors off");
  }
  if (!d.commands.try_push(c)) {
    return command::encode_error(r.id, ErrorCode::kUnavailable,
                                 "the control thread's command queue is full; try again");
  }
  d.pending[c.id] = {client, r.id, r.kind, drivers::platform::now_ns()};
  OperatorCommand logged;
  logged.kind = r.kind;
  logged.command_id = c.id;
  logged.x_m = r.x_m;
  logged.y_m = r.y_m;
  logged.has_z = r.kind == CommandKind::kGoTo && r.z_m.has_value();
  logged.z_m = logged.has_z ? *r.z_m : 0.0;
  logged.has_height = r.kind == CommandKind::kTakeOff && r.height_m.has_value();
  logged.height_m = logged.has_height ? *r.height_m : 0.0;
  log_command(d, logged, peer);
  spdlog::info("command {} from uid {} (pid {})", command::command_name(r.kind), peer.uid,
               peer.pid);
  return std::nullopt;  // answered when the control thread has stepped it
}

std::optional<std::string> get(const DaemonCore& d, const command::Request& r) {
  const nlohmann::json all = tuning_object(d.tuning);
  if (r.key.empty()) {
    return command::encode_ok(r.id, {{"values", all}});
  }
  if (!all.contains(r.key)) {
    return command::encode_error(r.id, ErrorCode::kUnknownKey,
                                 "\"" + r.key +
                                     "\" is not a parameter that can be read or set in "
                                     "flight; `get` lists them");
  }
  return command::encode_ok(r.id, {{"key", r.key}, {"value", all.at(r.key)}});
}

std::optional<std::string> set(DaemonCore& d, const command::Request& r, const Peer& peer) {
  if (!tuning_object(d.tuning).contains(r.key)) {
    return command::encode_error(r.id, ErrorCode::kUnknownKey,
                                 "\"" + r.key +
                                     "\" is not a parameter that can be set in flight; "
                                     "`get` lists them");
  }
  auto next = apply_setting(d, d.tuning, r.key, r.value);
  if (!next) {
    return command::encode_error(r.id, ErrorCode::kBadArgument, next.error().message);
  }
  if (!d.tunings.try_push(*next)) {
    return command::encode_error(r.id, ErrorCode::kUnavailable,
                                 "the control thread has not taken the previous settings yet");
  }
  d.tuning = *next;
  const nlohmann::json value = tuning_object(d.tuning).at(r.key);
  OperatorCommand logged;
  logged.kind = r.kind;
  r.key.copy(logged.key.data(), logged.key.size() - 1);
  logged.value = value.get<double>();
  log_command(d, logged, peer);
  spdlog::info("set {} = {} by uid {} (pid {})", r.key, value.dump(), peer.uid, peer.pid);
  return command::encode_ok(r.id, {{"key", r.key}, {"value", value}});
}

// `profile start|stop|report` (docs/profiling.md). The files are written here, off the RT
// threads; a long session's trace takes a moment, during which other clients wait.
std::optional<std::string> profile(DaemonCore& d, const command::Request& r, const Peer& peer) {
  const std::uint64_t overruns = d.control_loop.stats().overruns;
  const std::int64_t now = drivers::platform::now_ns();
  Expected<nlohmann::json> result = make_error("unhandled profile action");
  switch (r.profile) {
    case command::ProfileAction::kStart: {
      std::filesystem::path dir = r.profile_dir;
      if (dir.empty()) {
        dir = !d.profile_dir.empty() ? d.profile_dir
                                     : std::filesystem::temp_directory_path() /
                                           ("fbpf-profile-" + std::to_string(::getpid()));
      }
      result = d.profiler.start(dir, overruns, now);
      if (result) {
        spdlog::info("profile started by uid {} (pid {}): {}", peer.uid, peer.pid, dir.string());
      }
      break;
    }
    case command::ProfileAction::kStop:
      result = d.profiler.stop(overruns, now);
      if (result) {
        spdlog::info("profile stopped by uid {} (pid {}): {}", peer.uid, peer.pid,
                     (*result)["files"]["table"].get<std::string>());
      }
      break;
    case command::ProfileAction::kReport:
      result = d.profiler.report(overruns, now);
      break;
  }
  if (!result) {
    return command::encode_error(r.id, ErrorCode::kUnavailable, result.error().message);
  }
  return command::encode_ok(r.id, *result);
}

std::optional<std::string> handle(DaemonCore& d, const command::Request& r, const Peer& peer,
                                  ClientId client) {
  switch (r.kind) {
    case CommandKind::kStatus:
      return command::encode_ok(r.id, status_object(d));
    case CommandKind::kVersion:
      return command::encode_ok(r.id,
                                {{"name", "fbpfd"}, {"version", FBPF_VERSION}, {"protocol", 1}});
    case CommandKind::kGet:
      return get(d, r);
    case CommandKind::kSet:
      return set(d, r, peer);
    case CommandKind::kProfile:
      return profile(d, r, peer);
    case CommandKind::kTakeOff:
    case CommandKind::kGoTo:
    case CommandKind::kHold:
    case CommandKind::kLand:
    case CommandKind::kStop:
      return flight_command(d, r, peer, client);
    case CommandKind::kWatch:
      break;  // the server keeps watchers itself
  }
  return command::encode_error(r.id, ErrorCode::kInternal, "unhandled command");
}

void log_event(const control::Event& e) {
  using K = control::EventKind;
  switch (e.kind) {
    case K::kStateChanged:
      spdlog::info("flight: {} -> {} ({})", control::to_string(e.from), control::to_string(e.to),
                   control::to_string(e.reason));
      break;
    case K::kCommandAccepted:
      spdlog::info("flight: {} accepted", control::to_string(e.command));
      break;
    case K::kCommandRejected:
      spdlog::warn("flight: {} rejected: {}", control::to_string(e.command),
                   control::to_string(e.reason));
      break;
    case K::kFailsafeRaised:
      spdlog::warn("failsafe {} raised: {}", control::to_string(e.failsafe),
                   control::to_string(e.reason));
      break;
    case K::kFailsafeCleared:
      spdlog::info("failsafe {} cleared", control::to_string(e.failsafe));
      break;
    case K::kGoalReached:
      spdlog::info("flight: goal reached");
      break;
    case K::kStepGap:
      spdlog::warn("control: a step came late (more than max_step_gap after the previous one)");
      break;
    case K::kInputRejected:
      spdlog::debug("control: input rejected: {}", control::to_string(e.reason));
      break;
  }
}

// The controller's answers to pending commands, and every event into the log.
void drain_events(DaemonCore& d) {
  control::Event e;
  while (d.events.try_pop(e)) {
    log_event(e);
    if (e.kind != control::EventKind::kCommandAccepted &&
        e.kind != control::EventKind::kCommandRejected) {
      continue;
    }
    const auto it = d.pending.find(e.command_id);
    if (it == d.pending.end()) {
      continue;
    }
    const PendingCommand p = it->second;
    d.pending.erase(it);
    ControlSnapshot s;
    d.snapshot.read(s);
    if (e.kind == control::EventKind::kCommandAccepted) {
      d.server->send(
          p.client,
          command::encode_ok(p.request_id, {{"accepted", command::command_name(p.kind)},
                                            {"state", control::to_string(s.state)},
                                            // The control step that took it (CLOCK_MONOTONIC).
                                            {"t_s", static_cast<double>(e.t_ns) / 1e9}}));
    } else {
      d.server->send(
          p.client, command::encode_error(p.request_id, ErrorCode::kRejected,
                                          std::string(command::command_name(p.kind)) +
                                              " rejected in " + control::to_string(s.state) + ": " +
                                              control::to_string(e.reason)));
    }
  }
}

void expire_pending(DaemonCore& d, std::int64_t now) {
  for (auto it = d.pending.begin(); it != d.pending.end();) {
    if (now - it->second.sent_ns < kAnswerTimeoutNs) {
      ++it;
      continue;
    }
    const bool closing = d.land_requested.load(std::memory_order_acquire);
    d.server->send(it->second.client,
                   command::encode_error(it->second.request_id,
                                         closing ? ErrorCode::kUnavailable : ErrorCode::kInternal,
                                         closing ? "fbpfd is shutting down: the command was not "
                                                   "flown"
                                                 : "the control thread did not answer in 1 s"));
    it = d.pending.erase(it);
  }
}

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  std::string s = out.str();
  if (s.find_first_of(".eEn") == std::string::npos) {
    s += ".0";  // a TOML float, so that float keys read it
  }
  return s;
}

}  // namespace

void run_command(DaemonCore& d, const std::stop_token& stop) {
  while (!stop.stop_requested()) {
    d.server->poll(kPollMs, drivers::platform::now_ns());
    drain_events(d);
    const std::int64_t now = drivers::platform::now_ns();
    expire_pending(d, now);
    if (d.server->stats().watchers > 0) {
      ControlSnapshot s;
      if (d.snapshot.read(s) != 0) {
        d.server->publish(telemetry_object(s), now);
      }
    }
    if (d.telemetry && d.telemetry->due(now)) {
      ControlSnapshot s;
      if (d.snapshot.read(s) != 0) {
        nlohmann::json t = telemetry_object(s);
        t["state_id"] = static_cast<int>(s.state);  // a number PlotJuggler can plot
        d.telemetry->maybe_send(t, s.t_ns, now);
      }
    }
  }
  drain_events(d);
}

CommandServer::Handler command_handler(DaemonCore& d) {
  return [&d](const command::Request& r, const Peer& peer, ClientId client) {
    try {
      return handle(d, r, peer, client);
    } catch (const std::exception& e) {
      return std::optional<std::string>(
          command::encode_error(r.id, ErrorCode::kInternal, std::string("fbpfd: ") + e.what()));
    }
  };
}

// ---- the in-flight parameters ----------------------------------------------------------------

// Each settable key: the configuration table and key that document and check it.
nlohmann::json tuning_object(const Tuning& t) {
  return {{"fbpf.lambda", t.field.lambda},
          {"fbpf.theta_cs_deg", t.field.theta_cs_hat_rad * core::kRadToDeg},
          {"fbpf.r_px", t.field.r_px},
          {"fbpf.s_px", t.field.s_px},
          {"fbpf.repulsive_weight", t.field.repulsive_weight},
          {"control.goal.cruise_speed_mps", t.goal.cruise_speed_mps},
          {"control.goal.slowdown_radius_m", t.goal.slowdown_radius_m},
          {"control.goal.min_speed_mps", t.goal.min_speed_mps},
          {"control.goal.goal_radius_m", t.goal.goal_radius_m}};
}

Expected<Tuning> apply_setting(const DaemonCore& d, const Tuning& current, const std::string& key,
                               const command::ParamValue& value) {
  const double* number = std::get_if<double>(&value);
  if (number == nullptr) {
    return make_error(key + ": expected a number", key);
  }
  // The configuration's reader checks the value: one table holding this key alone, then the
  // component's own validate() over the tuning in force with the key changed.
  const std::size_t dot = key.rfind('.');
  const std::string table = key.substr(0, dot);
  const std::string name = key.substr(dot + 1);
  const std::string text = "[" + table + "]\n" + name + " = " + format_number(*number) + "\n";
  auto parsed = config::parse_config(text, "set " + key);
  if (!parsed) {
    return Unexpected(parsed.error());
  }
  Tuning next = current;
  const config::Config& c = *parsed;
  if (key == "fbpf.lambda") next.field.lambda = c.fbpf.lambda;
  if (key == "fbpf.theta_cs_deg") next.field.theta_cs_hat_rad = c.fbpf.theta_cs_hat_rad;
  if (key == "fbpf.r_px") next.field.r_px = c.fbpf.r_px;
  if (key == "fbpf.s_px") next.field.s_px = c.fbpf.s_px;
  if (key == "fbpf.repulsive_weight") next.field.repulsive_weight = c.fbpf.repulsive_weight;
  if (key == "control.goal.cruise_speed_mps")
    next.goal.cruise_speed_mps = c.control.goal.cruise_speed_mps;
  if (key == "control.goal.slowdown_radius_m")
    next.goal.slowdown_radius_m = c.control.goal.slowdown_radius_m;
  if (key == "control.goal.min_speed_mps") next.goal.min_speed_mps = c.control.goal.min_speed_mps;
  if (key == "control.goal.goal_radius_m") next.goal.goal_radius_m = c.control.goal.goal_radius_m;
  if (auto ok = core::pf::validate(next.field); !ok) {
    return make_error("set " + key + ": " + ok.error().message, key);
  }
  control::ControlParams params = d.config.control;
  params.goal = next.goal;
  if (auto ok = control::validate(params); !ok) {
    return make_error("set " + key + ": " + ok.error().message, key);
  }
  const control::LambdaAdaptParams& a = params.shaping.lambda_adapt;
  if (a.enabled && !(next.field.lambda >= a.lambda_min && next.field.lambda <= a.lambda_max)) {
    return make_error("set " + key + ": with [control.lambda_adapt] on, lambda must lie in [" +
                          format_number(a.lambda_min) + ", " + format_number(a.lambda_max) + "]",
                      key);
  }
  return next;
}

}  // namespace fbpf::daemon
