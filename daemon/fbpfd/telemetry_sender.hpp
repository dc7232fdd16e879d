// Live telemetry for PlotJuggler (docs/profiling.md): one JSON object a UDP datagram, in the
// shape PlotJuggler's UDP server with its JSON parser reads (a top-level numeric "timestamp" in
// seconds, nested objects and arrays flattened by PlotJuggler into series names), at most
// [telemetry] rate_hz. Off unless [telemetry] udp names the destination (an IPv4 address and
// port, checked when the configuration loads).
//
// Thread context: the command thread (a normal thread: it formats and sends; the socket is
// non-blocking, so a full send buffer drops a datagram, counted, instead of waiting).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "core/common/expected.hpp"
#include "daemon/common/config.hpp"

namespace fbpf::daemon {

struct ControlSnapshot;

class TelemetrySender {
 public:
  // Opens the socket for `config`'s destination; null when telemetry is off. The error names
  // the destination.
  static Expected<std::unique_ptr<TelemetrySender>> open(const config::TelemetryConfig& config);
  ~TelemetrySender();
  TelemetrySender(const TelemetrySender&) = delete;
  TelemetrySender& operator=(const TelemetrySender&) = delete;

  // Sends `telemetry` (the watch object) stamped t_ns when a datagram is due at now_ns.
  void maybe_send(const nlohmann::json& telemetry, std::int64_t t_ns, std::int64_t now_ns);
  [[nodiscard]] bool due(std::int64_t now_ns) const { return now_ns >= next_ns_; }

  [[nodiscard]] std::uint64_t sent() const { return sent_; }
  [[nodiscard]] std::uint64_t errors() const { return errors_; }
  [[nodiscard]] const std::string& destination() const { return destination_; }

 private:
  TelemetrySender(int fd, std::string destination, std::int64_t period_ns)
      : fd_(fd), destination_(std::move(destination)), period_ns_(period_ns) {}

  int fd_ = -1;
  std::string destination_;
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t errors_ = 0;
};

}  // namespace fbpf::daemon
