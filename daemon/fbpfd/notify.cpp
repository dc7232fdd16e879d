#include "daemon/fbpfd/notify.hpp"

#include <cstdlib>

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include "core/common/units.hpp"

namespace fbpf::daemon {

namespace {

constexpr std::int64_t kStatusIntervalNs = core::kNsPerS;
// WATCHDOG=1 at a quarter of the interval: the log thread's turn may block for a device's open
// (a NatNet connect waits up to server_info_timeout_ms × server_info_attempts, 2 s by default),
// and a quarter of WatchdogSec=5s plus that still arrives in time.
constexpr std::int64_t kFeedsPerInterval = 4;

}  // namespace

std::string service_status(const nlohmann::json& status) {
  std::string text = status.value("summary", std::string("starting"));
  const auto devices = status.find("devices");
  if (devices == status.end() || !devices->is_array()) {
    return text;
  }
  bool first = true;
  for (const nlohmann::json& device : *devices) {
    if (device.value("state", std::string()) != "waiting") {
      continue;
    }
    text += first ? "; waiting for " : ", ";
    text += device.value("kind", std::string("device")) + " " + device.value("uri", std::string());
    first = false;
  }
  return text;
}

ServiceNotifier::ServiceNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");  // NOLINT(concurrency-mt-unsafe): start-up
  active_ = socket != nullptr && *socket != '\0';
  std::uint64_t usec = 0;
  // > 0 only when WATCHDOG_USEC is set and WATCHDOG_PID (if set) is this process.
  if (active_ && sd_watchdog_enabled(0, &usec) > 0) {
    watchdog_ns_ = static_cast<std::int64_t>(usec) * core::kNsPerUs;
  }
}

void ServiceNotifier::send(const std::string& message) const {
  if (!active_) {
    return;
  }
  if (const int r = sd_notify(0, message.c_str()); r < 0) {
    spdlog::debug("sd_notify: error {}", -r);
  }
}

void ServiceNotifier::ready(const std::string& status) const {
  send("READY=1\nSTATUS=" + status);
}

void ServiceNotifier::stopping(const std::string& status) const {
  send("STOPPING=1\nSTATUS=" + status);
}

bool ServiceNotifier::status_due(std::int64_t now_ns) const {
  return active_ && now_ns - last_status_ns_ >= kStatusIntervalNs;
}

void ServiceNotifier::update(std::int64_t now_ns, std::uint64_t control_cycles,
                             const std::string& status) {
  if (!active_) {
    return;
  }
  if (!status.empty() && status != last_status_) {
    send("STATUS=" + status);
    last_status_ = status;
  }
  if (!status.empty()) {
    last_status_ns_ = now_ns;
  }
  if (watchdog_ns_ <= 0 || now_ns - last_feed_ns_ < watchdog_ns_ / kFeedsPerInterval) {
    return;
  }
  if (fed_once_ && control_cycles == fed_cycles_) {
    return;  // the control thread did not step since the last feeding: let the watchdog fire
  }
  if (!fed_once_ && control_cycles == 0) {
    return;  // not stepped yet
  }
  send("WATCHDOG=1");
  fed_once_ = true;
  fed_cycles_ = control_cycles;
  last_feed_ns_ = now_ns;
}

}  // namespace fbpf::daemon
