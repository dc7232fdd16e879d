#include "daemon/fbpfd/telemetry_sender.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace fbpf::daemon {

Expected<std::unique_ptr<TelemetrySender>> TelemetrySender::open(
    const config::TelemetryConfig& config) {
  if (config.udp.empty()) {
    return std::unique_ptr<TelemetrySender>();
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(config.port);
  if (::inet_pton(AF_INET, config.host.c_str(), &to.sin_addr) != 1) {
    return make_error("[telemetry] udp: \"" + config.udp + "\" is not IPV4:PORT", "telemetry.udp");
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return make_error("[telemetry] udp " + config.udp + ": socket: " + std::strerror(errno));
  }
  // Connected: send() goes to the one destination, and an ICMP refusal shows as an error.
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    return make_error("[telemetry] udp " + config.udp + ": " + why);
  }
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / config.rate_hz));
  return std::unique_ptr<TelemetrySender>(new TelemetrySender(fd, config.udp, period_ns));
}

TelemetrySender::~TelemetrySender() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

void TelemetrySender::maybe_send(const nlohmann::json& telemetry, std::int64_t t_ns,
                                 std::int64_t now_ns) {
  if (!due(now_ns)) {
    return;
  }
  // On the grid of the period from the first datagram, never more often than it.
  next_ns_ =
      next_ns_ == 0 || now_ns - next_ns_ > period_ns_ ? now_ns + period_ns_ : next_ns_ + period_ns_;
  nlohmann::json datagram = telemetry;
  datagram["timestamp"] = static_cast<double>(t_ns) / 1e9;
  const std::string text = datagram.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (::send(fd_, text.data(), text.size(), MSG_DONTWAIT | MSG_NOSIGNAL) ==
      static_cast<ssize_t>(text.size())) {
    ++sent_;
  } else {
    ++errors_;  // no listener yet (ECONNREFUSED), or a full buffer: the next one goes
  }
}

}  // namespace fbpf::daemon
