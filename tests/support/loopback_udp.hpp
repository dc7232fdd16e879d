// A UDP socket on 127.0.0.1 for tests that play the far side of a link (a simulated Crazyflie,
// a peer): bound to a port the kernel picks, closed on destruction. Thread context: one thread
// at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace fbpf::test {

class LoopbackUdpSocket {
 public:
  LoopbackUdpSocket() : fd_(socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bound_ = bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t n = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
    port_ = ntohs(a.sin_port);
  }
  ~LoopbackUdpSocket() { close(fd_); }
  LoopbackUdpSocket(const LoopbackUdpSocket&) = delete;
  LoopbackUdpSocket& operator=(const LoopbackUdpSocket&) = delete;

  // False when socket() or bind() failed.
  [[nodiscard]] bool bound() const { return bound_; }
  [[nodiscard]] std::uint16_t port() const { return port_; }

  // The next datagram within `timeout_ms` into `buffer` (its sender in `from`): the bytes
  // received, 0 on timeout or error.
  std::size_t receive(std::span<std::uint8_t> buffer, int timeout_ms, sockaddr_in& from) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) {
      return 0;
    }
    socklen_t n = sizeof from;
    const ssize_t got =
        recvfrom(fd_, buffer.data(), buffer.size(), 0, reinterpret_cast<sockaddr*>(&from), &n);
    return got > 0 ? static_cast<std::size_t>(got) : 0;
  }
  void send_to(std::span<const std::uint8_t> bytes, const sockaddr_in& to) {
    sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }

 private:
  int fd_;
  bool bound_ = false;
  std::uint16_t port_ = 0;
};

}  // namespace fbpf::test
