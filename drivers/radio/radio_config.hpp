// The [radio] configuration table (config/fbpf.toml documents every key) and the link and
// radio-thread options it gives. Plain data: the configuration loader fills it.
// Thread context: any.
#pragma once

#include <cstdint>
#include <string>

#include "core/common/units.hpp"
#include "drivers/radio/open_link.hpp"
#include "drivers/radio/radio_worker.hpp"

namespace fbpf::drivers::radio {

struct RadioConfig {
  std::string uri = "radio://0/80/2M/E7E7E7E7E7";
  std::int64_t power = 3;       // 0 = -18, 1 = -12, 2 = -6, 3 = 0 dBm
  std::int64_t arc = 3;         // hardware retransmissions, 0-15
  std::int64_t ard_bytes = 32;  // wait for an ack payload of this many bytes, 0-32
  std::int64_t control_timeout_ms = 1000;
  std::int64_t out_timeout_ms = 100;
  std::int64_t in_timeout_ms = 10;
  std::int64_t reopen_period_ms = 500;
  std::int64_t poll_period_ms = 10;
  std::int64_t idle_wait_us = 1000;
  std::int64_t max_resends = 100;
  // A setpoint older than this is not sent nor resent (dropped, counted): newest-only.
  std::int64_t max_setpoint_age_ms = 100;
  // On connect (docs/daemon.md §vehicle): the log and param TOCs, the parameters below, a log
  // block of the battery, the supervisor and the onboard estimate at log_period_ms.
  bool telemetry = true;
  std::int64_t log_period_ms = 100;
  // Where the TOCs are cached by CRC; empty: $CACHE_DIRECTORY/toc (systemd's CacheDirectory=),
  // else $XDG_CACHE_HOME/fbpf/toc or ~/.cache/fbpf/toc.
  std::string toc_cache_dir;
  // stabilizer.estimator (the firmware's StateEstimatorType: 1 complementary, 2 Kalman, 3 UKF;
  // -1 leaves it alone) and the external pose's standard deviations, locSrv.extPosStdDev (m) and
  // locSrv.extQuatStdDev (rad; 0 leaves either alone).
  std::int64_t estimator = 2;
  double ext_pos_std_dev_m = 0.01;
  double ext_quat_std_dev_rad = 4.5e-3;
};

[[nodiscard]] inline LinkOptions link_options(const RadioConfig& c) {
  LinkOptions o;
  o.power = static_cast<std::uint8_t>(c.power);
  o.arc = static_cast<std::uint8_t>(c.arc);
  o.ard = static_cast<std::uint8_t>(0x80 | c.ard_bytes);
  o.timeouts = {static_cast<unsigned>(c.control_timeout_ms),
                static_cast<unsigned>(c.out_timeout_ms), static_cast<unsigned>(c.in_timeout_ms)};
  o.reopen_period_ns = c.reopen_period_ms * core::kNsPerMs;
  return o;
}

[[nodiscard]] inline WorkerOptions worker_options(const RadioConfig& c) {
  WorkerOptions o;
  o.poll_period_ns = c.poll_period_ms * core::kNsPerMs;
  o.idle_wait_ns = c.idle_wait_us * core::kNsPerUs;
  o.max_resends = static_cast<std::uint32_t>(c.max_resends);
  o.max_setpoint_age_ns = c.max_setpoint_age_ms * core::kNsPerMs;
  return o;
}

}  // namespace fbpf::drivers::radio
