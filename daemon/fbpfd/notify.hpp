// fbpfd's side of the systemd notify protocol (sd_notify(3), through libsystemd): READY=1 once
// the threads run, STATUS= in words a person reads in `systemctl status`, WATCHDOG=1 only while
// the control thread's cycle counter advances, STOPPING=1 on shutdown (docs/daemon.md §6).
// Without NOTIFY_SOCKET (not started by systemd) every call does nothing.
//
// Threads: ready() and stopping() are called by the main thread (Daemon::run), update() by the
// log thread only; neither is RT. They share no state but what the constructor set.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace fbpf::daemon {

// The STATUS= text of a status object (status_object()): its summary line, then each device
// that is not open yet: "idle; waiting for mocap natnet://127.0.0.1:1510?...".
[[nodiscard]] std::string service_status(const nlohmann::json& status);

class ServiceNotifier {
 public:
  // Reads NOTIFY_SOCKET and WATCHDOG_USEC (and WATCHDOG_PID) from the environment, once.
  ServiceNotifier();

  // Whether systemd (or a test playing it) listens.
  [[nodiscard]] bool active() const { return active_; }
  // The watchdog interval systemd asked for (WatchdogSec=), 0 when there is none.
  [[nodiscard]] std::int64_t watchdog_ns() const { return watchdog_ns_; }

  void ready(const std::string& status) const;
  void stopping(const std::string& status) const;

  // One turn of the log thread. Sends STATUS= when `status` changed, and WATCHDOG=1 at a quarter
  // of the watchdog interval provided `control_cycles` advanced since the last feeding: a control
  // loop that stopped stepping is not fed for, and systemd restarts the service after WatchdogSec=.
  void update(std::int64_t now_ns, std::uint64_t control_cycles, const std::string& status);

  // update()'s own throttle: whether a new status text is due (once a second), so the caller
  // builds one only then.
  [[nodiscard]] bool status_due(std::int64_t now_ns) const;

 private:
  void send(const std::string& message) const;

  bool active_ = false;
  std::int64_t watchdog_ns_ = 0;
  // The log thread's own.
  std::string last_status_;
  std::int64_t last_status_ns_ = 0;
  std::int64_t last_feed_ns_ = 0;
  std::uint64_t fed_cycles_ = 0;
  bool fed_once_ = false;
};

}  // namespace fbpf::daemon
