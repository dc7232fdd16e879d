#include "drivers/radio/udp_link.hpp"

#include <array>
#include <cerrno>
#include <cstring>

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "core/common/units.hpp"

namespace fbpf::drivers::radio {

namespace {

using core::kNsPerMs;
// Room for one more byte than a CRTP frame, so that an oversize datagram is seen as such.
constexpr std::size_t kReceiveBytes = crtp::kMaxFrameBytes + 1;

Expected<int> connected_socket(const std::string& host, std::uint16_t port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* results = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = getaddrinfo(host.c_str(), service.c_str(), &hints, &results); rc != 0) {
    return make_error("udp://" + host + ":" + service + ": " + gai_strerror(rc));
  }
  int fd = -1;
  std::string error = "no address";
  for (addrinfo* a = results; a != nullptr && fd < 0; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd >= 0 && connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      error = std::strerror(errno);
      close(fd);
      fd = -1;
    }
  }
  freeaddrinfo(results);
  if (fd < 0) {
    return make_error("udp://" + host + ":" + service + ": " + error);
  }
  return fd;
}

bool wait_readable(int fd, std::int64_t timeout_ns) {
  pollfd p{fd, POLLIN, 0};
  const int timeout_ms = static_cast<int>((timeout_ns + kNsPerMs - 1) / kNsPerMs);
  return poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace

Expected<std::unique_ptr<UdpLink>> UdpLink::open(const UdpUri& uri) {
  auto fd = connected_socket(uri.host, uri.port);
  if (!fd) {
    return Unexpected(fd.error());
  }
  std::unique_ptr<UdpLink> link(new UdpLink(*fd, uri.handshake));
  link->counters_.connected = true;
  link->counters_.has_acks = false;
  if (uri.handshake) {
    constexpr std::uint8_t kConnect = 0xF3;
    if (send(*fd, &kConnect, 1, MSG_DONTWAIT | MSG_NOSIGNAL) != 1) {
      return make_error(to_string(LinkUri{uri}) +
                        ": sending the handshake: " + std::strerror(errno));
    }
  }
  return link;
}

UdpLink::~UdpLink() {
  if (handshake_) {
    constexpr std::uint8_t kDisconnect = 0xF4;
    (void)send(fd_, &kDisconnect, 1, MSG_DONTWAIT | MSG_NOSIGNAL);
  }
  close(fd_);
}

bool UdpLink::read_one(crtp::Packet& out, std::int64_t timeout_ns) {
  while (timeout_ns <= 0 || wait_readable(fd_, timeout_ns)) {
    std::array<std::uint8_t, kReceiveBytes> buffer{};
    const ssize_t n = recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) {
      // Nothing waiting, or an ICMP error (peer not listening) reported on the socket.
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        ++counters_.io_errors;
      }
      return false;
    }
    auto packet = crtp::packet_from_frame(
        {buffer.data(), std::min(static_cast<std::size_t>(n), buffer.size())});
    if (!packet) {
      ++counters_.bad_responses;  // empty or oversize datagram: dropped, keep reading
      timeout_ns = 0;
      continue;
    }
    out = *packet;
    ++counters_.downlink_packets;
    return true;
  }
  return false;
}

Exchange UdpLink::exchange(const crtp::Packet& up, std::int64_t /*now_ns*/) {
  Exchange result;
  std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
  const std::size_t size = up.write_frame(frame);
  ++counters_.sent;
  if (send(fd_, frame.data(), size, MSG_DONTWAIT | MSG_NOSIGNAL) != static_cast<ssize_t>(size)) {
    ++counters_.io_errors;
    ++counters_.consecutive_failures;
    result.error = LinkError::kIo;
    return result;
  }
  ++counters_.acked;  // "delivered to the socket": UDP has no acks
  counters_.consecutive_failures = 0;
  result.status.acked = true;
  result.has_downlink = read_one(result.downlink, 0);
  return result;
}

bool UdpLink::receive(crtp::Packet& out, std::int64_t timeout_ns) {
  return read_one(out, timeout_ns);
}

std::vector<std::uint16_t> scan_udp(const std::string& host, std::uint16_t first_port, int count,
                                    int timeout_ms) {
  std::vector<std::uint16_t> found;
  for (int i = 0; i < count; ++i) {
    const auto port = static_cast<std::uint16_t>(first_port + i);
    auto link = UdpLink::open({host, port});
    if (!link) {
      continue;
    }
    crtp::Packet reply;
    const Exchange e = (*link)->exchange(crtp::null_packet(), 0);
    if (e.error == LinkError::kNone &&
        (e.has_downlink || (*link)->receive(reply, std::int64_t{timeout_ms} * kNsPerMs))) {
      found.push_back(port);
    }
  }
  return found;
}

}  // namespace fbpf::drivers::radio
