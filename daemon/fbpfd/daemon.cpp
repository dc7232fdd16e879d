#include "daemon/fbpfd/daemon.hpp"

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include <spdlog/spdlog.h>

#include "core/common/units.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "core/proto/crtp/commander.hpp"
#include "daemon/common/camera_calibration.hpp"
#include "daemon/fbpfd/daemon_state.hpp"
#include "drivers/camera/open_camera.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/uri.hpp"

namespace fbpf::daemon {

namespace platform = drivers::platform;

CommandServer::Handler command_handler(DaemonCore& d);  // command_handler.cpp

namespace {

constexpr std::int64_t kShutdownPollNs = 10 * core::kNsPerMs;
// After motors off is asked for: steps that must have gone out before the control thread stops.
constexpr std::uint64_t kMotorsOffSteps = 5;
// The final stop setpoint's wait for the link.
constexpr std::int64_t kFinalStopWaitNs = 300 * core::kNsPerMs;

// The camera model the controller and the tracker share: the configuration's calibration or
// [camera_model], else an ideal pinhole of the configured frame size.
Expected<core::vision::CameraModel> camera_model(const config::Config& c) {
  auto model = config::camera_model_from(c.vision, c.camera.width_px, c.camera.height_px);
  if (!model) {
    return Unexpected(model.error());
  }
  return model;
}

config::Config with_localization(config::Config c) {
  c.vision.tracker.localization = c.localization;
  c.control.failsafe.localization = c.localization;
  return c;
}

void wait_for(const std::stop_token& urgent, std::int64_t until_ns, const auto& done) {
  while (!done() && !urgent.stop_requested() && platform::now_ns() < until_ns) {
    platform::sleep_for_ns(kShutdownPollNs);
  }
}

}  // namespace

Expected<core::pf::ImageBodyMap> image_body_map(const core::vision::CameraModel& camera) {
  const core::vision::CameraParams& p = camera.params();
  Eigen::Matrix3d k;
  k << p.fx_px, 0.0, p.cx_px, 0.0, p.fy_px, p.cy_px, 0.0, 0.0, 1.0;
  return core::pf::ImageBodyMap::create(k, core::pf::downward_camera_rotation());
}

Expected<void> check_config(const config::Config& raw) {
  const config::Config c = with_localization(raw);
  if (auto uri = drivers::radio::parse_link_uri(c.radio.uri); !uri) {
    return make_error("[radio] uri: " + uri.error().message, "radio.uri");
  }
  // The camera object is made (its URI and query taken apart) but not started: nothing opens.
  if (auto camera = drivers::camera::open_camera(c.camera.uri, c.camera); !camera) {
    return make_error("[camera] uri: " + camera.error().message, "camera.uri");
  }
  auto model = camera_model(c);
  if (!model) {
    return make_error("camera model: " + model.error().message, "vision.calibration");
  }
  auto tracker = core::vision::Tracker::create(c.vision.tracker, *model);
  if (!tracker) {
    return make_error("[vision]: " + tracker.error().message, "vision");
  }
  auto image_body = image_body_map(*model);
  if (!image_body) {
    return make_error("camera model: " + image_body.error().message, "vision.calibration");
  }
  auto controller = core::control::FlightController::create(c.control, c.fbpf, *image_body);
  if (!controller) {
    return make_error("[control]: " + controller.error().message, "control");
  }
  return {};
}

struct Daemon::Impl {
  DaemonCore d;
  bool started = false;
  bool stopped = false;

  void stop_all();
};

Daemon::Daemon(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Daemon::~Daemon() {
  impl_->stop_all();
}

const std::filesystem::path& Daemon::socket_path() const {
  return impl_->d.server->options().socket_path;
}

Expected<std::unique_ptr<Daemon>> Daemon::create(DaemonOptions options) {
  if (auto ok = check_config(options.config); !ok) {
    return Unexpected(ok.error());
  }
  auto impl = std::make_unique<Impl>();
  DaemonCore& d = impl->d;
  d.config = with_localization(std::move(options.config));
  d.config_path = std::move(options.config_path);
  d.before_control_step = std::move(options.before_control_step);
  d.profile_dir = std::move(options.profile_dir);
  auto model = camera_model(d.config);
  if (!model) {
    return Unexpected(model.error());
  }
  d.camera_model = *model;
  auto image_body = image_body_map(d.camera_model);
  if (!image_body) {
    return Unexpected(image_body.error());
  }
  auto controller = control::FlightController::create(d.config.control, d.config.fbpf, *image_body);
  if (!controller) {
    return Unexpected(controller.error());
  }
  d.controller.emplace(std::move(*controller));
  d.features.reserve(kMaxVisionFeatures);
  d.tuning = {d.config.control.goal, d.config.fbpf};
  d.radio_uri = d.config.radio.uri;
  d.mocap_uri = d.config.mocap_uri;
  d.camera_uri = d.config.camera.uri;
  d.radio_slot = {.kind = platform::DeviceKind::kRadio, .uri = d.radio_uri};
  d.mocap_slot = {.kind = platform::DeviceKind::kMocap, .uri = d.mocap_uri};
  d.camera_slot = {.kind = platform::DeviceKind::kCamera, .uri = d.camera_uri};
  if (!d.config_path.empty()) {
    std::ifstream in(d.config_path);
    std::ostringstream text;
    text << in.rdbuf();
    d.config_text = text.str();
  }
  auto log_dir = resolve_log_dir(d.config.daemon.log_dir);
  if (!log_dir) {
    return Unexpected(log_dir.error());
  }
  d.flight_log = make_flight_log(d, *log_dir);
  d.flight_log_on = d.flight_log != nullptr;
  if (d.flight_log_on) {
    spdlog::info("flight log: one file a flight in {}", log_dir->string());
  } else {
    spdlog::info("flight log: off ([daemon] log_dir = \"{}\"{})", d.config.daemon.log_dir,
                 d.config.daemon.log_dir == "auto" ? ", and no $LOGS_DIRECTORY" : "");
  }

  const config::DaemonConfig& dc = d.config.daemon;
  CommandServerOptions server;
  server.socket_path = dc.socket;
  server.group = dc.group;
  server.max_clients = static_cast<std::size_t>(dc.max_clients);
  server.idle_timeout_ns = dc.idle_timeout_ms * core::kNsPerMs;
  auto telemetry = TelemetrySender::open(d.config.telemetry);
  if (!telemetry) {
    return Unexpected(telemetry.error());
  }
  d.telemetry = std::move(*telemetry);
  auto opened = CommandServer::open(server, command_handler(d));
  if (!opened) {
    return Unexpected(opened.error());
  }
  d.server = std::move(*opened);
  if (!dc.group.empty() && !d.server->group_resolved()) {
    spdlog::warn(
        "command socket: group \"{}\" does not exist: only root may send mutating "
        "commands",
        dc.group);
  }
  if (!d.server->group_error().empty()) {
    spdlog::warn("{}", d.server->group_error());
  }
  return std::unique_ptr<Daemon>(new Daemon(std::move(impl)));
}

Expected<void> Daemon::start() {
  Impl& m = *impl_;
  DaemonCore& d = m.d;
  if (m.started) {
    return {};
  }
  m.started = true;
  d.started_ns = platform::now_ns();
  d.memory_lock_requested = d.config.daemon.lock_memory;
  if (d.memory_lock_requested) {
    d.memory = platform::lock_memory();
    if (d.memory.locked()) {
      spdlog::info("memory: {}", d.memory.describe());
    } else {
      spdlog::warn("memory: {}", d.memory.describe());
    }
  }
  if (!d.profile_dir.empty()) {
    auto profile =
        d.profiler.start(d.profile_dir, d.control_loop.stats().overruns, platform::now_ns());
    if (!profile) {
      return make_error("--profile: " + profile.error().message);
    }
    spdlog::info("profiling into {} until fbpfd stops", d.profile_dir.string());
  }
  const config::DaemonConfig& dc = d.config.daemon;
  struct Start {
    const platform::ThreadOptions& options;
    std::optional<platform::RtThread>& slot;
    void (*body)(DaemonCore&, const std::stop_token&);
  };
  const Start starts[] = {{dc.control, d.control_thread, run_control},
                          {dc.vision, d.vision_thread, run_vision},
                          {dc.command, d.command_thread, run_command},
                          {dc.log, d.log_thread, run_log}};
  for (const Start& s : starts) {
    auto thread = platform::RtThread::start(
        s.options, [&d, body = s.body](const std::stop_token& stop) { body(d, stop); });
    if (!thread) {
      return make_error(s.options.name + " thread: " + thread.error().message);
    }
    platform::log_thread_report(thread->report());
    {
      // The command thread may already be serving `status`.
      const std::scoped_lock lock(d.devices_mutex);
      d.threads.push_back(thread->report());
    }
    s.slot.emplace(std::move(*thread));
  }
  spdlog::info("fbpfd {} running: command socket {}, radio {}, mocap {}, camera {}", FBPF_VERSION,
               d.server->options().socket_path.string(), d.radio_uri, d.mocap_uri, d.camera_uri);
  return {};
}

int Daemon::run(const std::stop_token& graceful, const std::stop_token& urgent) {
  DaemonCore& d = impl_->d;
  d.notifier.ready(service_status(status_object(d, /*command_stats=*/false)));
  while (!graceful.stop_requested() && !urgent.stop_requested()) {
    platform::sleep_for_ns(kShutdownPollNs * 5);
  }
  ControlSnapshot s;
  d.snapshot.read(s);
  const bool land_first = !urgent.stop_requested() && control::airborne(s.state);
  d.notifier.stopping(land_first ? "stopping: landing first" : "stopping");
  if (land_first) {
    spdlog::info("stopping: landing first (at most {} ms; a second signal stops the motors now)",
                 d.config.daemon.land_timeout_ms);
    d.land_requested.store(true, std::memory_order_release);
    const std::int64_t until =
        platform::now_ns() + d.config.daemon.land_timeout_ms * core::kNsPerMs;
    wait_for(urgent, until, [&] {
      ControlSnapshot now;
      d.snapshot.read(now);
      return !control::airborne(now.state);
    });
    d.snapshot.read(s);
    if (control::airborne(s.state)) {
      spdlog::warn("stopping: {} before touchdown: motors off in {}",
                   urgent.stop_requested() ? "second signal" : "landing timed out",
                   control::to_string(s.state));
    } else {
      spdlog::info("stopping: landed");
    }
  }
  d.land_requested.store(true, std::memory_order_release);
  impl_->stop_all();
  spdlog::info("fbpfd stopped");
  return 0;
}

// Motors off first (through the control thread while it runs, then one last stop setpoint
// directly), then every thread, devices last.
void Daemon::Impl::stop_all() {
  if (stopped) {
    return;
  }
  stopped = true;
  d.land_requested.store(true, std::memory_order_release);
  d.motors_off_requested.store(true, std::memory_order_release);
  if (d.control_thread) {
    const std::int64_t until = platform::now_ns() + 10 * kControlPeriodNs;
    while (d.motors_off_steps.load(std::memory_order_acquire) < kMotorsOffSteps &&
           platform::now_ns() < until) {
      platform::sleep_for_ns(kControlPeriodNs / 2);
    }
    d.control_thread->stop();
  }
  // The control thread is gone: this thread is now the radio cells' only producer.
  if (drivers::radio::RadioWorker* radio = d.radio_ptr.load(std::memory_order_acquire)) {
    const std::uint64_t sent = radio->status().setpoints_sent;
    radio->publish_setpoint(core::proto::crtp::encode_stop_setpoint(), platform::now_ns());
    const std::int64_t until = platform::now_ns() + kFinalStopWaitNs;
    while (radio->status().setpoints_sent == sent && platform::now_ns() < until) {
      platform::sleep_for_ns(core::kNsPerMs);
    }
  }
  for (auto* t : {&d.vision_thread, &d.command_thread, &d.log_thread}) {
    if (*t) {
      (*t)->stop();
    }
  }
  if (d.capture) {
    d.capture->stop();
  }
  if (d.camera) {
    d.camera->stop();
  }
  if (d.mocap) {
    d.mocap->stop();
  }
  if (d.radio) {
    d.radio->stop();
  }
  // Every writer has stopped: the session's files are complete.
  if (d.profiler.active()) {
    auto written = d.profiler.stop(d.control_loop.stats().overruns, platform::now_ns());
    if (written) {
      spdlog::info("profile written: {}", (*written)["files"]["table"].get<std::string>());
    } else {
      spdlog::error("profile: {}", written.error().message);
    }
  }
}

}  // namespace fbpf::daemon
