// fbpf's configuration: one TOML file, one table per component (docs/design.md §3), loaded into
// typed structs. Unknown tables and keys, wrong types and out-of-range values are rejected
// with the file, the line and the key. config/fbpf.toml documents every key.
// Thread context: thread-bound (start-up and tools).
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/expected.hpp"
#include "core/control/params.hpp"
#include "core/fbpf/params.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/localization.hpp"
#include "core/vision/tracker.hpp"
#include "drivers/camera/options.hpp"
#include "drivers/mocap/natnet/natnet_options.hpp"
#include "drivers/platform/rt_thread.hpp"
#include "drivers/radio/radio_config.hpp"

namespace fbpf::config {

// The vision front end: the tracker's knobs, and where the camera model comes from.
struct VisionConfig {
  core::vision::TrackerConfig tracker;  // [vision]
  // [vision] calibration: an OpenCV YAML/XML calibration file; empty when none is given.
  std::string calibration_file;
  // [camera_model]: intrinsics written in the configuration itself (absent: none).
  std::optional<core::vision::CameraParams> camera;
};

// [daemon]: each thread of fbpfd (docs/design.md §1) with its SCHED_FIFO priority (0 =
// SCHED_OTHER, 1..99 FIFO) and CPU (-1 = not pinned). The defaults suit a 4-core laptop: CPU 0
// keeps the IRQs and the normal threads; control highest (docs/realtime.md §3); the radio and
// mocap threads beside control, capture and vision one core each. Without the privileges a
// thread runs SCHED_OTHER, and its ThreadReport says why.
struct DaemonConfig {
  // The command socket (docs/command-protocol.md).
  std::string socket = "/run/fbpf/fbpfd.sock";
  std::string group = "fbpf";  // may send mutating commands (root always may); "" = root only
  std::int64_t max_clients = 16;
  std::int64_t idle_timeout_ms = 60'000;
  // mlockall when it is safe (drivers/platform/rt_thread.hpp); false: never.
  bool lock_memory = true;
  // SIGTERM/SIGINT while airborne: land, then motors off; at most this long, then motors off.
  std::int64_t land_timeout_ms = 20'000;
  // A device not there yet (or whose open failed) is tried again after this, doubling up to
  // the maximum.
  std::int64_t reopen_min_ms = 250;
  std::int64_t reopen_max_ms = 5'000;
  // The flight log (docs/flight-log.md): one MCAP file a flight in this directory. "auto": the
  // service's $LOGS_DIRECTORY (systemd's LogsDirectory=) when set, else none; "off": none.
  std::string log_dir = "auto";
  drivers::platform::ThreadOptions capture{.name = "capture", .fifo_priority = 70, .cpu = 2};
  drivers::platform::ThreadOptions vision{.name = "vision", .fifo_priority = 60, .cpu = 3};
  drivers::platform::ThreadOptions control{.name = "control", .fifo_priority = 80, .cpu = 1};
  drivers::platform::ThreadOptions radio{.name = "radio", .fifo_priority = 75, .cpu = 1};
  drivers::platform::ThreadOptions mocap{.name = "mocap", .fifo_priority = 72, .cpu = 1};
  drivers::platform::ThreadOptions command{.name = "command", .fifo_priority = 0, .cpu = -1};
  drivers::platform::ThreadOptions log{.name = "log", .fifo_priority = 0, .cpu = -1};
};

// [telemetry]: live JSON datagrams for PlotJuggler's UDP source (docs/profiling.md). Off unless
// `udp` names the destination.
struct TelemetryConfig {
  std::string udp;   // "IPv4:port" as written; "" = off
  std::string host;  // its address and port, checked at load
  std::uint16_t port = 0;
  double rate_hz = 50.0;  // (0, 100]: at most the control loop's rate
};

struct Config {
  // [localization]: set once here; vision.tracker.localization and
  // control.failsafe.localization are copies of it.
  core::vision::LocalizationRule localization;
  core::pf::FieldParams fbpf;                                    // [fbpf]
  drivers::mocap::natnet::NatNetOptions mocap;                   // [mocap]
  std::string mocap_uri = "natnet://127.0.0.1?local=127.0.0.1";  // [mocap] uri, as written
  drivers::radio::RadioConfig radio;                             // [radio]
  drivers::camera::Options camera;                               // [camera]
  VisionConfig vision;                                           // [vision], [camera_model]
  core::control::ControlParams control;                          // [control] and its sub-tables
  DaemonConfig daemon;                                           // [daemon] and its sub-tables
  TelemetryConfig telemetry;                                     // [telemetry]
};

// Parses TOML text; `source` names it in errors (a path, or "<command line>").
[[nodiscard]] Expected<Config> parse_config(std::string_view text, std::string_view source);

// The most a text file of fbpf's own (configuration, calibration, arena, features) may hold:
// fbpf.toml is 18 KiB; anything near this is not one of them.
inline constexpr std::size_t kMaxTextFileBytes = 1 << 20;

// Reads and parses a file. A missing, unreadable or oversized (> kMaxTextFileBytes) file is an
// error that says so.
[[nodiscard]] Expected<Config> load_config(const std::filesystem::path& path);

}  // namespace fbpf::config
