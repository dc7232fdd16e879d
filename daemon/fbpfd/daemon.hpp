// fbpfd: the threads of docs/design.md §1 in one process, wired end to end.
//
//   capture ──frame pool (newest)──► vision ──latest cell──┐
//   mocap ──latest cell (pose)──────────────────────────────┼─► control (100 Hz) ──► radio
//   command ──SPSC ring (commands, tuning)──────────────────┘        │ setpoint and external
//      ▲                                                             │ pose: latest cells
//      └──SPSC ring (events), latest cell (snapshot)─────────────────┘
//   log: opens the devices (with back-off when they are not there yet), drains driver events
//   into the log, measures the rates.
//
// The control thread is the only one that decides what the vehicle does: the command thread
// turns requests into control::Commands and answers each once the flight state table accepted or
// rejected it. Devices may be absent at start: each is reported `waiting` with the error that
// names its URI and is opened when it appears; a device lost in flight triggers the controller's
// failsafe (pose stale → controlled descent; vision lost → goal-only or hold; a dead link → the
// Crazyflie's own watchdog) while its driver reopens it.
//
// Shutdown (run()): the first stop request lands the vehicle when it is airborne (bounded by
// [daemon] land_timeout_ms), then stops the motors; the urgent one stops them at once. The last
// setpoint sent is always the motors-off one.
//
// Thread context: create(), start(), run() and the destructor on the main thread.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <stop_token>
#include <string>

#include "core/common/expected.hpp"
#include "daemon/common/config.hpp"

namespace fbpf::daemon {

struct DaemonOptions {
  config::Config config;
  std::filesystem::path config_path;  // shown in status; "" when built in code
  // Fault injection for tests (docs/testing.md): called on the control thread at the start of
  // every step, so that blocking in it stalls the control loop as a bug would. fbpfd's
  // executable never sets it.
  std::function<void()> before_control_step;
  // A latency profile of the whole run into this directory (docs/profiling.md): started with the
  // threads, its files written when the daemon stops. Empty: none (fbpfctl profile may start one).
  std::filesystem::path profile_dir;
};

class Daemon {
 public:
  // Checks everything the configuration implies (the controller's and the tracker's parameters
  // against the camera model, the URIs, the calibration) and binds the command socket. Opens no
  // device.
  static Expected<std::unique_ptr<Daemon>> create(DaemonOptions options);
  ~Daemon();  // stops every thread (motors off first), removes the socket
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Starts the threads (memory locked first when configured and safe). Devices are opened by the
  // log thread as they appear. The error says which thread could not be created.
  Expected<void> start();

  // Serves until `graceful` is requested (or the daemon ends on its own): lands if airborne,
  // then stops the motors and every thread. `urgent` cuts the landing short: motors off now.
  // Returns the exit status: 0.
  int run(const std::stop_token& graceful, const std::stop_token& urgent);

  // The command socket's path.
  [[nodiscard]] const std::filesystem::path& socket_path() const;

 private:
  struct Impl;
  explicit Daemon(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Everything `fbpfd --check-config` checks, without opening a device or binding the socket: the
// file (done by the loader), the URIs, the camera model and the parameters' cross-checks.
[[nodiscard]] Expected<void> check_config(const config::Config& config);

}  // namespace fbpf::daemon
