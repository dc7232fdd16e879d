// The inside of fbpfd (daemon/fbpfd/daemon.hpp): what each thread owns and what crosses between
// threads. Internal to daemon/fbpfd; the sources split by thread:
//   daemon.cpp          create, start, run (the main thread), shutdown
//   control_loop.cpp    the control thread and the vision thread (RT)
//   devices.cpp         the log thread: opening devices with back-off, driver events, rates
//   vehicle.cpp         the log thread: the vehicle's log and param on connect, its log packets
//   command_handler.cpp the command thread: requests, deferred replies, tuning
//   status.cpp          the status and telemetry objects
//   profiler.cpp        the latency profile's stages, trace and files
//   notify.cpp          systemd's notify protocol (READY, STATUS, WATCHDOG, STOPPING)
//
// Ownership. RT threads touch only their own members, the cells and the rings. The log and
// command threads share DeviceSlot's text under `devices_mutex` (neither is RT). Device objects
// (the radio worker, the camera, the NatNet receiver) are created by the log thread and published
// to the RT threads by a release store of their pointer; they live until shutdown, after the
// threads that read them have been joined.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/common/mocap_pose.hpp"
#include "core/control/flight_controller.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "core/rt/counter.hpp"
#include "core/rt/latency_histogram.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/localization.hpp"
#include "core/vision/tracker.hpp"
#include "daemon/common/config.hpp"
#include "daemon/fbpfd/command_server.hpp"
#include "daemon/fbpfd/control_snapshot.hpp"
#include "daemon/fbpfd/flight_log.hpp"
#include "daemon/fbpfd/notify.hpp"
#include "daemon/fbpfd/profiler.hpp"
#include "daemon/fbpfd/telemetry_sender.hpp"
#include "drivers/camera/camera.hpp"
#include "drivers/camera/capture_thread.hpp"
#include "drivers/mocap/natnet/natnet_receiver.hpp"
#include "drivers/platform/device_status.hpp"
#include "drivers/platform/periodic_loop.hpp"
#include "drivers/platform/rt_thread.hpp"
#include "drivers/radio/log_param_client.hpp"
#include "drivers/radio/radio_worker.hpp"

namespace fbpf::daemon {

namespace control = core::control;

inline constexpr std::int64_t kControlPeriodNs = 10'000'000;  // 100 Hz (docs/design.md §1)
// The tracker's own limit on max_features: a vision result always fits.
inline constexpr std::size_t kMaxVisionFeatures = 2000;

// One feature as the vision thread hands it to the control thread (plain data: the cell copies
// it bytewise).
struct VisionFeature {
  double u_px = 0.0;  // undistorted pixels
  double v_px = 0.0;
  bool inlier = false;
};

// The newest tracker result: the paper's feature set (tracked features, age >= 1).
struct VisionResult {
  std::int64_t stamp_ns = 0;      // the frame's capture time (CLOCK_MONOTONIC)
  std::int64_t published_ns = 0;  // when the vision thread published it
  std::uint64_t frame_index = 0;
  std::uint64_t sequence = 0;  // the camera's frame counter
  std::int32_t inliers = 0;
  std::int32_t tracked = 0;
  std::int32_t detected = 0;
  bool lost = false;  // the localization rule, as the tracker counts it
  std::int64_t process_ns = 0;
  std::uint32_t count = 0;
  std::array<VisionFeature, kMaxVisionFeatures> features{};
};

// The vehicle's own telemetry, the newest log packet of the block the daemon starts on connect
// (vehicle.cpp; docs/daemon.md): log thread → control thread, status.
struct VehicleTelemetry {
  std::int64_t t_ns = 0;        // when the packet was read (CLOCK_MONOTONIC); 0: none yet
  std::int64_t vehicle_ms = 0;  // the firmware's timestamp, unwrapped
  bool battery = false;         // pm.vbat and pm.state are in the block
  double vbat_v = 0.0;
  std::int8_t pm_state = 0;  // PMStates (core/control/failsafe_monitors.hpp)
  bool supervisor = false;   // supervisor.info is in the block
  std::uint16_t supervisor_info = 0;
  bool estimate = false;  // stateEstimate.x/y/z and yaw are in the block
  double estimate_m[3] = {0.0, 0.0, 0.0};
  double estimate_yaw_rad = 0.0;
  std::uint64_t packets = 0;        // log packets of the block decoded
  std::uint64_t bad_packets = 0;    // of the block's id but not decodable as its variables
  std::uint64_t other_packets = 0;  // other downlink (console, replies): ignored
};

// What happened on connect (vehicle.cpp), for status; under devices_mutex.
struct VehicleSetup {
  std::string state = "waiting";  // waiting, off, ok, partial (warnings), failed
  std::size_t log_toc = 0, param_toc = 0;
  bool log_toc_cached = false, param_toc_cached = false;
  std::string cache_dir;                // empty: no cache
  std::vector<std::string> variables;   // in the log block
  std::vector<std::string> params_set;  // "name=value", each confirmed by the echo
  std::vector<std::string> warnings;    // a variable or parameter the firmware lacks
  std::vector<std::string> errors;      // what failed (names the URI)
};

// The log thread's own decoding state for the vehicle's log block.
struct VehicleLog {
  bool running = false;
  drivers::radio::LogBlock block;
  // Each value's place in the block, or -1 when the firmware lacks it.
  int vbat = -1, pm_state = -1, supervisor = -1, x = -1, y = -1, z = -1, yaw = -1;
  core::proto::crtp::LogTimestampUnwrapper clock;
  VehicleTelemetry last;  // the newest values and the counters, as published
};

// An in-flight tuning, validated by the command thread, applied by the control thread.
struct Tuning {
  control::GoalParams goal;
  core::pf::FieldParams field;
};

// What the log thread knows of one device beyond its driver's status: the open attempts.
struct DeviceSlot {
  drivers::platform::DeviceKind kind = drivers::platform::DeviceKind::kCamera;
  std::string uri;
  bool opened = false;
  std::uint64_t attempts = 0;
  std::string last_error;  // of the last open attempt; names the URI
  std::int64_t next_attempt_ns = 0;
  std::int64_t backoff_ns = 0;
};

// A command waiting for the control thread's accept or reject.
struct PendingCommand {
  ClientId client = 0;
  std::uint64_t request_id = 0;
  core::proto::command::CommandKind kind = core::proto::command::CommandKind::kStatus;
  std::int64_t sent_ns = 0;
};

// What the vision thread works on once the camera is open: handed over with one release store.
struct VisionSource {
  drivers::camera::Camera* camera = nullptr;
  core::vision::Tracker* tracker = nullptr;
};

struct Rates {
  double control_hz = 0.0;
  double vision_hz = 0.0;
  double camera_hz = 0.0;
  double mocap_hz = 0.0;
  double setpoints_hz = 0.0;  // delivered to the link
  double poses_hz = 0.0;      // external poses delivered
};

struct DaemonCore {
  config::Config config;
  std::filesystem::path config_path;
  std::function<void()> before_control_step;  // DaemonOptions'; tests only
  std::string config_text;  // the file as read at start-up (for the flight log's /config)
  core::vision::CameraModel camera_model = core::vision::CameraModel::ideal(2, 2);
  std::string radio_uri, mocap_uri, camera_uri;
  std::int64_t started_ns = 0;

  // ---- cells and rings ----
  core::rt::LatestCell<core::MocapPose> pose_cell;      // mocap → control
  core::rt::LatestCell<VisionResult> vision_cell;       // vision → control
  core::rt::LatestCell<ControlSnapshot> snapshot;       // control → command, log
  core::rt::SpscRing<control::Command> commands{32};    // command → control
  core::rt::SpscRing<Tuning> tunings{8};                // command → control
  core::rt::SpscRing<control::Event> events{256};       // control → command
  core::rt::Counter events_dropped;                     // written by control
  core::rt::LatestCell<VehicleTelemetry> vehicle_cell;  // log → control, status
  // The flight log (flight_log.hpp), when [daemon] log_dir names a directory.
  bool flight_log_on = false;                                 // set before the threads start
  core::rt::SpscRing<FlightSample> flight_samples{1024};      // control → log (10 s)
  core::rt::Counter flight_samples_dropped;                   // written by control
  core::rt::SpscRing<OperatorCommand> operator_commands{64};  // command → log
  core::rt::Counter operator_commands_dropped;                // written by command

  // The latency profile: stage histograms and trace rings the RT threads write, sessions the
  // command thread starts and stops, the log thread drains (profiler.hpp).
  Profiler profiler;
  std::filesystem::path profile_dir;  // `fbpfd --profile DIR`: a session for the whole run

  // ---- devices: created by the log thread, read by RT threads once published ----
  std::unique_ptr<drivers::radio::RadioWorker> radio;
  std::atomic<drivers::radio::RadioWorker*> radio_ptr{nullptr};
  std::unique_ptr<drivers::camera::Camera> camera;
  std::unique_ptr<drivers::camera::CaptureThread> capture;
  std::optional<core::vision::Tracker> tracker;
  std::atomic<VisionSource*> vision_source{nullptr};
  VisionSource vision_source_storage;
  std::unique_ptr<drivers::mocap::natnet::NatNetReceiver> mocap;
  std::atomic<bool> mocap_running{false};

  mutable std::mutex devices_mutex;  // log and command threads only
  DeviceSlot radio_slot, camera_slot, mocap_slot;
  Rates rates;                                                  // under devices_mutex
  FlightLogStatus flight_log_status;                            // under devices_mutex
  VehicleSetup vehicle_setup;                                   // under devices_mutex
  std::vector<drivers::platform::ThreadReport> device_threads;  // under devices_mutex

  // ---- threads ----
  drivers::platform::MemoryLockReport memory;
  bool memory_lock_requested = false;
  // control, vision, command, log; under devices_mutex (start() appends while status reads)
  std::vector<drivers::platform::ThreadReport> threads;
  std::optional<drivers::platform::RtThread> control_thread, vision_thread, command_thread,
      log_thread;

  // ---- control thread (owned) ----
  std::optional<control::FlightController> controller;
  drivers::platform::PeriodicLoop control_loop{{.period_ns = kControlPeriodNs}};
  VisionResult vision_local;                // the control thread's copy of the newest result
  FlightSample flight_sample;               // filled each step for the flight log
  std::vector<core::pf::Feature> features;  // reserved to kMaxVisionFeatures
  core::rt::LatencyHistogram step_time;
  // Shutdown requests, from the main thread.
  std::atomic<bool> land_requested{false};
  std::atomic<bool> motors_off_requested{false};
  std::atomic<std::uint64_t> motors_off_steps{0};  // steps stepped since motors off was asked

  // ---- vision thread (owned) ----
  VisionResult vision_out;
  core::rt::Counter vision_frames;
  core::rt::Counter vision_rejected;
  core::rt::LatencyHistogram vision_process;

  // ---- command thread (owned) ----
  std::unique_ptr<CommandServer> server;
  std::unordered_map<std::uint32_t, PendingCommand> pending;
  std::uint32_t next_command_id = 0;
  Tuning tuning;  // the tuning in force (the command thread is its only writer)
  std::unique_ptr<TelemetrySender> telemetry;  // [telemetry] udp, or null (off)

  // ---- log thread (owned) ----
  std::uint64_t last_vision_frames = 0, last_camera_frames = 0, last_control_cycles = 0,
                last_mocap_frames = 0, last_setpoints = 0, last_poses = 0;
  std::int64_t last_rates_ns = 0;
  FlightLogPtr flight_log;  // null: no flight log
  VehicleLog vehicle_log;
  ServiceNotifier notifier;  // update() here; ready() and stopping() from the main thread
};

// ---- thread bodies and helpers (one file each, see above) ----
void run_control(DaemonCore& d, const std::stop_token& stop);
void run_vision(DaemonCore& d, const std::stop_token& stop);
void run_log(DaemonCore& d, const std::stop_token& stop);
void run_command(DaemonCore& d, const std::stop_token& stop);

// The vehicle's log and param (vehicle.cpp), on the log thread. On connect, before the radio
// worker owns the link: the TOCs, the parameters, the log block; failures are recorded in
// vehicle_setup and logged, never fatal, but a Crazyflie that answers nothing keeps the radio
// waiting (reopened with back-off), so that its setup happens when it is there. Then each turn: the
// worker's downlink (the log thread is its one consumer) decoded into vehicle_cell. How long the
// first request (the log reset, resent every 50 ms) waits for the Crazyflie.
inline constexpr std::int64_t kVehicleProbeNs = 300'000'000;
// An error (naming the URI) when the Crazyflie does not answer at all (no reply to the log reset
// within kVehicleProbeNs): the caller leaves the radio waiting and tries again when it reopens.
[[nodiscard]] Expected<void> setup_vehicle(DaemonCore& d, drivers::radio::Link& link);
void read_vehicle_downlink(DaemonCore& d, std::int64_t now_ns);
[[nodiscard]] nlohmann::json vehicle_status(const DaemonCore& d);

// Status and telemetry (status.cpp).
[[nodiscard]] nlohmann::json flight_log_object(const FlightLogStatus& s);
// `command_stats`: the command server's counters, which only the command thread may read (the
// main and log threads pass false: systemd's STATUS= line needs none of them).
[[nodiscard]] nlohmann::json status_object(const DaemonCore& d, bool command_stats = true);
[[nodiscard]] nlohmann::json telemetry_object(const ControlSnapshot& s);
[[nodiscard]] const char* failsafe_name(control::Failsafe f);
[[nodiscard]] nlohmann::json failsafe_list(std::uint32_t bits);

// The in-flight parameters `get` and `set` know (command_handler.cpp).
[[nodiscard]] nlohmann::json tuning_object(const Tuning& t);
// Parses and checks `set KEY VALUE` into a copy of `current`, with the configuration file's own
// reader and checks; the error names the key.
[[nodiscard]] Expected<Tuning> apply_setting(const DaemonCore& d, const Tuning& current,
                                             const std::string& key,
                                             const core::proto::command::ParamValue& value);

// The controller's camera geometry: K of the camera model, the downward mounting.
[[nodiscard]] Expected<core::pf::ImageBodyMap> image_body_map(
    const core::vision::CameraModel& camera);

}  // namespace fbpf::daemon
