// fbpfd's log thread (daemon/fbpfd/daemon_state.hpp): opens each device when it appears, with
// back-off, and hands it to its RT thread; logs driver events; measures the rates once a second;
// keeps systemd's STATUS= current and feeds its watchdog while the control loop steps (notify.hpp);
// writes the flight log (flight_log.hpp).
// A normal thread: it may block (a NatNet connect waits for the server's answer), allocate and log.
#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

#include "core/common/units.hpp"
#include "daemon/fbpfd/daemon_state.hpp"
#include "drivers/camera/open_camera.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/open_link.hpp"
#include "drivers/radio/radio_config.hpp"

namespace fbpf::daemon {

namespace {

namespace platform = drivers::platform;
constexpr std::int64_t kTurnNs = 50 * core::kNsPerMs;

// The log thread's wait between turns, cut short by stop.
void nap(const std::stop_token& stop, std::int64_t ns) {
  const std::int64_t until = platform::now_ns() + ns;
  while (!stop.stop_requested() && platform::now_ns() < until) {
    platform::sleep_for_ns(std::min<std::int64_t>(until - platform::now_ns(), kTurnNs));
  }
}

bool due(DaemonCore& d, DeviceSlot& slot, std::int64_t now) {
  const std::scoped_lock lock(d.devices_mutex);
  return !slot.opened && now >= slot.next_attempt_ns;
}

// An open attempt failed: the error (which names the URI) is kept, the next try backs off.
void failed(DaemonCore& d, DeviceSlot& slot, const std::string& error, std::int64_t now) {
  const config::DaemonConfig& c = d.config.daemon;
  bool first = false;
  {
    const std::scoped_lock lock(d.devices_mutex);
    first = slot.attempts == 0 || slot.last_error != error;
    ++slot.attempts;
    slot.last_error = error;
    slot.backoff_ns = slot.backoff_ns == 0
                          ? c.reopen_min_ms * core::kNsPerMs
                          : std::min(slot.backoff_ns * 2, c.reopen_max_ms * core::kNsPerMs);
    slot.next_attempt_ns = now + slot.backoff_ns;
  }
  // Once per distinct error, then quietly (a service waiting at boot for its dongle).
  if (first) {
    spdlog::warn("{} waiting: {} (retrying with back-off up to {} ms)",
                 platform::to_string(slot.kind), error, c.reopen_max_ms);
  }
}

void opened(DaemonCore& d, DeviceSlot& slot, const platform::ThreadReport& report) {
  {
    const std::scoped_lock lock(d.devices_mutex);
    slot.opened = true;
    d.device_threads.push_back(report);
  }
  spdlog::info("{} {}: open", platform::to_string(slot.kind), slot.uri);
  platform::log_thread_report(report);
}

void open_radio(DaemonCore& d, std::int64_t now) {
  auto link =
      drivers::radio::open_link(d.radio_uri, drivers::radio::link_options(d.config.radio), now);
  if (!link) {
    failed(d, d.radio_slot, d.radio_uri + ": " + link.error().message, now);
    return;
  }
  // The vehicle's log and param first, while this thread still owns the link (vehicle.cpp). A
  // Crazyflie that answers nothing (off, out of range, a simulator not up yet) is waited for:
  // the link closes and reopens with back-off, and the setup is done when it answers.
  if (auto answered = setup_vehicle(d, **link); !answered) {
    failed(d, d.radio_slot, answered.error().message, now);
    return;
  }
  drivers::radio::WorkerOptions options = drivers::radio::worker_options(d.config.radio);
  options.thread = d.config.daemon.radio;
  options.profile = &d.profiler.radio;
  auto worker = std::make_unique<drivers::radio::RadioWorker>(std::move(*link), options);
  auto report = worker->start();
  if (!report) {
    failed(d, d.radio_slot, d.radio_uri + ": radio thread: " + report.error().message, now);
    return;
  }
  d.radio = std::move(worker);
  d.radio_ptr.store(d.radio.get(), std::memory_order_release);
  opened(d, d.radio_slot, *report);
}

void open_mocap(DaemonCore& d, std::int64_t now) {
  drivers::mocap::natnet::ReceiverOptions options;
  options.thread = d.config.daemon.mocap;
  auto receiver =
      drivers::mocap::natnet::NatNetReceiver::start(d.config.mocap, d.pose_cell, options);
  if (!receiver) {
    failed(d, d.mocap_slot, d.mocap_uri + ": " + receiver.error().message, now);
    return;
  }
  d.mocap = std::move(*receiver);
  d.mocap_running.store(true, std::memory_order_release);
  opened(d, d.mocap_slot, d.mocap->report());
}

void open_camera(DaemonCore& d, std::int64_t now) {
  auto camera = drivers::camera::open_camera(d.camera_uri, d.config.camera);
  if (!camera) {
    failed(d, d.camera_slot, d.camera_uri + ": " + camera.error().message, now);
    return;
  }
  if (auto started = (*camera)->start(); !started) {
    failed(d, d.camera_slot, started.error().message, now);
    return;
  }
  const drivers::camera::Format& format = (*camera)->format();
  // Whole frames of the model's size, or one field of them (half the rows) when the tracker
  // follows one field.
  const core::vision::CameraModel& model = d.camera_model;
  if (format.width_px != model.width_px() ||
      (format.height_px != model.height_px() && format.height_px * 2 != model.height_px())) {
    (*camera)->stop();
    failed(d, d.camera_slot,
           d.camera_uri + ": frames are " + std::to_string(format.width_px) + "x" +
               std::to_string(format.height_px) + " but the camera model is " +
               std::to_string(model.width_px()) + "x" + std::to_string(model.height_px()),
           now);
    return;
  }
  auto tracker =
      core::vision::Tracker::create(d.config.vision.tracker, d.camera_model,
                                    {.now_ns = [](void*) { return platform::now_ns(); }});
  if (!tracker) {
    (*camera)->stop();
    failed(d, d.camera_slot, d.camera_uri + ": tracker: " + tracker.error().message, now);
    return;
  }
  drivers::camera::CaptureOptions options;
  options.thread = d.config.daemon.capture;
  auto capture = drivers::camera::CaptureThread::start(**camera, options);
  if (!capture) {
    (*camera)->stop();
    failed(d, d.camera_slot, d.camera_uri + ": capture thread: " + capture.error().message, now);
    return;
  }
  d.camera = std::move(*camera);
  d.tracker.emplace(std::move(*tracker));
  d.capture = std::move(*capture);
  d.vision_source_storage = {d.camera.get(), &*d.tracker};
  d.vision_source.store(&d.vision_source_storage, std::memory_order_release);
  spdlog::info("camera {}: {}x{}, {}{}", d.camera_uri, format.width_px, format.height_px,
               d.camera->format().description,
               format.rate_hz > 0.0 ? fmt::format(", {:.2f} Hz", format.rate_hz) : "");
  opened(d, d.camera_slot, d.capture->report());
}

void log_mocap_events(DaemonCore& d) {
  if (!d.mocap_running.load(std::memory_order_acquire)) {
    return;
  }
  drivers::mocap::natnet::NatNetEvent e;
  using Kind = drivers::mocap::natnet::NatNetEvent::Kind;
  while (d.mocap->pop_event(e)) {
    switch (e.kind) {
      case Kind::kMalformed:
        spdlog::warn("mocap {}: {} malformed datagram(s) (message {}), counted", d.mocap_uri,
                     e.count, e.message_id);
        break;
      case Kind::kTruncated:
        spdlog::warn("mocap {}: {} truncated datagram(s) ({} bytes), counted", d.mocap_uri, e.count,
                     e.value);
        break;
      case Kind::kModelDefinitions:
        if (e.value < 0) {
          spdlog::warn("mocap {}: the rigid body \"{}\" is not in Motive's model definitions",
                       d.mocap_uri, d.config.mocap.body);
        } else {
          spdlog::info("mocap {}: following rigid body id {}", d.mocap_uri, e.value);
        }
        break;
      case Kind::kServerInfo:
        spdlog::info("mocap {}: the server sent its info again (restarted?)", d.mocap_uri);
        break;
    }
  }
}

double rate(std::uint64_t now_count, std::uint64_t& last, double dt_s) {
  const double r = dt_s > 0.0 ? static_cast<double>(now_count - last) / dt_s : 0.0;
  last = now_count;
  return r;
}

void measure_rates(DaemonCore& d, std::int64_t now) {
  if (now - d.last_rates_ns < core::kNsPerS) {
    return;
  }
  const double dt = d.last_rates_ns == 0 ? 0.0 : static_cast<double>(now - d.last_rates_ns) / 1e9;
  d.last_rates_ns = now;
  Rates r;
  r.control_hz = rate(d.control_loop.stats().cycles, d.last_control_cycles, dt);
  r.vision_hz = rate(d.vision_frames.load(), d.last_vision_frames, dt);
  r.camera_hz = rate(d.camera ? d.camera->stats().frames : 0, d.last_camera_frames, dt);
  r.mocap_hz = rate(d.mocap_running.load(std::memory_order_acquire)
                        ? d.mocap->client().stats().published.load(std::memory_order_relaxed)
                        : 0,
                    d.last_mocap_frames, dt);
  if (d.radio) {
    const drivers::radio::LinkStatus s = d.radio->status();
    r.setpoints_hz = rate(s.setpoints_sent, d.last_setpoints, dt);
    r.poses_hz = rate(s.poses_sent, d.last_poses, dt);
  }
  const std::scoped_lock lock(d.devices_mutex);
  d.rates = r;
}

}  // namespace

void run_log(DaemonCore& d, const std::stop_token& stop) {
  while (!stop.stop_requested()) {
    const std::int64_t now = platform::now_ns();
    if (due(d, d.radio_slot, now)) {
      open_radio(d, now);
    }
    if (due(d, d.camera_slot, now)) {
      open_camera(d, now);
    }
    if (!stop.stop_requested() && due(d, d.mocap_slot, platform::now_ns())) {
      open_mocap(d, platform::now_ns());
    }
    log_mocap_events(d);
    read_vehicle_downlink(d, platform::now_ns());
    measure_rates(d, platform::now_ns());
    flight_log_turn(d, platform::now_ns());
    d.profiler.drain();
    if (const std::int64_t t = platform::now_ns(); d.notifier.active()) {
      d.notifier.update(t, d.control_loop.stats().cycles,
                        d.notifier.status_due(t)
                            ? service_status(status_object(d, /*command_stats=*/false))
                            : "");
    }
    nap(stop, kTurnNs);
  }
  flight_log_stop(d);
}

}  // namespace fbpf::daemon
