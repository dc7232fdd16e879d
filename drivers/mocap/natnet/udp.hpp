// A UDP/IPv4 socket, owned (RAII), with the few options NatNet needs. Opening and option
// calls are start-up work; send_to() and receive() are plain system calls fit for an RT
// thread (no allocation, no locks). Thread context: thread-bound.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "core/common/expected.hpp"

namespace fbpf::drivers::mocap::natnet {

struct Endpoint {
  std::uint32_t ip = 0;  // host byte order
  std::uint16_t port = 0;
  friend constexpr bool operator==(const Endpoint&, const Endpoint&) = default;
};

class UdpSocket {
 public:
  UdpSocket() = default;
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // A non-blocking socket bound to `local` (ip 0 = INADDR_ANY, port 0 = ephemeral). With
  // `reuse_address`, SO_REUSEADDR is set before binding (several receivers of one group).
  [[nodiscard]] static Expected<UdpSocket> open(Endpoint local, bool reuse_address);

  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  // The bound address (the ephemeral port after open()).
  [[nodiscard]] Endpoint local() const;

  // Joins `group` on the interface whose address is `interface_ip` (never INADDR_ANY).
  [[nodiscard]] Expected<void> join_multicast(std::uint32_t group, std::uint32_t interface_ip);
  // Sends multicast through the interface whose address is `interface_ip`; loops copies back
  // to local receivers (so a client on the same host receives them).
  [[nodiscard]] Expected<void> set_multicast_interface(std::uint32_t interface_ip);
  // Asks for an SO_RCVBUF of `bytes`; returns what the kernel granted.
  int set_receive_buffer(int bytes);
  [[nodiscard]] Expected<void> enable_broadcast();

  // Sends one datagram; false on failure (errno kept).
  bool send_to(Endpoint to, std::span<const std::uint8_t> datagram) const;
  // Receives one datagram into `buffer` without blocking. Returns its full length (which may
  // exceed the buffer: the datagram was truncated), 0 when none is waiting, -1 on error.
  long receive(std::span<std::uint8_t> buffer, Endpoint& from) const;

 private:
  explicit UdpSocket(int fd) : fd_(fd) {}
  int fd_ = -1;
};

// The IPv4 address of `host`: a dotted quad as it is, else a host name resolved by the system's
// resolver (getaddrinfo(3), AF_INET: /etc/hosts, DNS, mDNS as nsswitch.conf says). The error
// names the host. Start-up work: it may block on the network.
[[nodiscard]] Expected<std::uint32_t> resolve_ipv4(const std::string& host);

// Waits until one of the sockets is readable or `timeout_ns` passes (poll(2)). Returns a bit
// mask: bit i set when sockets[i] is readable; 0 on timeout or interruption.
unsigned wait_readable(std::span<const UdpSocket* const> sockets, std::int64_t timeout_ns);

}  // namespace fbpf::drivers::mocap::natnet
