#include "drivers/mocap/natnet/udp.hpp"

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "drivers/mocap/natnet/natnet_options.hpp"

namespace fbpf::drivers::mocap::natnet {

namespace {

sockaddr_in to_sockaddr(Endpoint e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(e.port);
  a.sin_addr.s_addr = htonl(e.ip);
  return a;
}

std::string errno_text(const char* what) {
  return std::string(what) + ": " + std::strerror(errno);
}

constexpr std::int64_t kNsPerMs = 1'000'000;

}  // namespace

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) {
      ::close(fd_);
    }
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

Expected<UdpSocket> UdpSocket::open(Endpoint local, bool reuse_address) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return make_error(errno_text("socket"));
  }
  UdpSocket socket(fd);
  if (reuse_address) {
    const int on = 1;
    if (::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on) != 0) {
      return make_error(errno_text("SO_REUSEADDR"));
    }
  }
  const sockaddr_in address = to_sockaddr(local);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    char ip[INET_ADDRSTRLEN] = {0};
    ::inet_ntop(AF_INET, &address.sin_addr, ip, sizeof ip);
    return make_error(
        errno_text(("bind " + std::string(ip) + ":" + std::to_string(local.port)).c_str()));
  }
  return socket;
}

Endpoint UdpSocket::local() const {
  sockaddr_in a{};
  socklen_t length = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &length) != 0) {
    return {};
  }
  return Endpoint{ntohl(a.sin_addr.s_addr), ntohs(a.sin_port)};
}

Expected<void> UdpSocket::join_multicast(std::uint32_t group, std::uint32_t interface_ip) {
  ip_mreq request{};
  request.imr_multiaddr.s_addr = htonl(group);
  request.imr_interface.s_addr = htonl(interface_ip);
  if (::setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &request, sizeof request) != 0) {
    return make_error(errno_text("IP_ADD_MEMBERSHIP"));
  }
  return {};
}

Expected<void> UdpSocket::set_multicast_interface(std::uint32_t interface_ip) {
  in_addr address{};
  address.s_addr = htonl(interface_ip);
  if (::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_IF, &address, sizeof address) != 0) {
    return make_error(errno_text("IP_MULTICAST_IF"));
  }
  const unsigned char loop = 1;
  if (::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) {
    return make_error(errno_text("IP_MULTICAST_LOOP"));
  }
  return {};
}

int UdpSocket::set_receive_buffer(int bytes) {
  (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes);
  int granted = 0;
  socklen_t length = sizeof granted;
  (void)::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &granted, &length);
  return granted;
}

Expected<void> UdpSocket::enable_broadcast() {
  const int on = 1;
  if (::setsockopt(fd_, SOL_SOCKET, SO_BROADCAST, &on, sizeof on) != 0) {
    return make_error(errno_text("SO_BROADCAST"));
  }
  return {};
}

bool UdpSocket::send_to(Endpoint to, std::span<const std::uint8_t> datagram) const {
  const sockaddr_in address = to_sockaddr(to);
  const ssize_t sent = ::sendto(fd_, datagram.data(), datagram.size(), MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&address), sizeof address);
  return sent == static_cast<ssize_t>(datagram.size());
}

long UdpSocket::receive(std::span<std::uint8_t> buffer, Endpoint& from) const {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  // MSG_TRUNC: the return value is the datagram's real length even when it did not fit.
  const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_TRUNC,
                               reinterpret_cast<sockaddr*>(&address), &length);
  if (n < 0) {
    return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
  }
  from = Endpoint{ntohl(address.sin_addr.s_addr), ntohs(address.sin_port)};
  return n;
}

unsigned wait_readable(std::span<const UdpSocket* const> sockets, std::int64_t timeout_ns) {
  pollfd fds[4] = {};
  const std::size_t n = sockets.size() < 4 ? sockets.size() : 4;
  for (std::size_t i = 0; i < n; ++i) {
    fds[i].fd = sockets[i] != nullptr ? sockets[i]->fd() : -1;
    fds[i].events = POLLIN;
  }
  const std::int64_t timeout_ms = timeout_ns <= 0 ? 0 : (timeout_ns + kNsPerMs - 1) / kNsPerMs;
  const int ready = ::poll(fds, n, static_cast<int>(timeout_ms));
  if (ready <= 0) {
    return 0;
  }
  unsigned mask = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if ((fds[i].revents & (POLLIN | POLLERR)) != 0) {
      mask |= 1U << i;
    }
  }
  return mask;
}

Expected<std::uint32_t> resolve_ipv4(const std::string& host) {
  std::uint32_t ip = 0;
  if (parse_ipv4(host, ip)) {
    return ip;
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    return make_error("cannot resolve \"" + host + "\" to an IPv4 address: " +
                          (rc == EAI_SYSTEM ? std::strerror(errno) : ::gai_strerror(rc)),
                      "uri");
  }
  ip = ntohl(reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr.s_addr);
  ::freeaddrinfo(found);
  return ip;
}

}  // namespace fbpf::drivers::mocap::natnet
