// The live world's CRTP over UDP (docs/crtp.md §5): one datagram one packet; what the world
// answers itself (the scan probe, the link echo and source, the version queries), and the rest on
// its way to the firmware model through the uplink ring.
#include <algorithm>
#include <array>
#include <vector>

#include <poll.h>
#include <sys/socket.h>

#include "daemon/world/live_world_impl.hpp"

namespace fbpf::world {

using namespace live;  // NOLINT(google-build-using-namespace): the world's own internals

void Vehicle::send_to(const sockaddr_in& to, const std::uint8_t* data, std::size_t size) {
  if (sendto(crtp_fd, data, size, MSG_DONTWAIT | MSG_NOSIGNAL,
             reinterpret_cast<const sockaddr*>(&to), sizeof to) == static_cast<ssize_t>(size)) {
    crtp_out.fetch_add(1, std::memory_order_relaxed);
  }
}

void LiveWorld::Impl::answer(Vehicle& v, const std::uint8_t* datagram, std::size_t size,
                             const sockaddr_in& from, std::int64_t t_ns) const {
  if (size == 1 && datagram[0] == crtp::kNullHeader) {
    // cflib's scan probe: CrazySim's bridge answers a lone 0xFF with 0xFF.
    v.crtp_scans.fetch_add(1, std::memory_order_relaxed);
    v.send_to(from, datagram, 1);
    return;
  }
  auto decoded = crtp::packet_from_frame({datagram, size});
  if (!decoded) {
    v.crtp_bad.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const crtp::Packet& p = *decoded;
  std::array<std::uint8_t, crtp::kMaxFrameBytes> reply{};
  if (p.is(crtp::Port::kLink, 0)) {
    v.send_to(from, datagram, size);  // echo: the packet back unchanged
    return;
  }
  if (p.is(crtp::Port::kLink, 1)) {
    reply[0] = crtp::make_header(crtp::Port::kLink, 1);
    std::copy(kLinkSourceBanner.begin(), kLinkSourceBanner.end(), reply.begin() + 1);
    v.send_to(from, reply.data(), reply.size());
    return;
  }
  if (p.is(crtp::Port::kPlatform, 1) && p.size == 1) {
    reply[0] = kVersionReplyHeader;
    reply[1] = p.data[0];
    std::size_t n = 2;
    const auto put = [&](std::string_view text) {
      std::copy(text.begin(), text.end(), reply.begin() + 2);
      n += text.size();
    };
    switch (static_cast<crtp::VersionCommand>(p.data[0])) {
      case crtp::VersionCommand::kProtocol: {
        // An int32, little-endian, as the firmware writes it.
        const auto version = static_cast<std::uint32_t>(world.setup.firmware.protocol_version);
        for (std::size_t i = 0; i < 4; ++i) {
          reply[2 + i] = static_cast<std::uint8_t>(version >> (8 * i));
        }
        n += 4;
        break;
      }
      case crtp::VersionCommand::kFirmware:
        put(kFirmwareTag);
        break;
      case crtp::VersionCommand::kDeviceType:
        put(kDeviceType);
        break;
      default:
        n = 0;  // unknown query: the firmware does not answer
        break;
    }
    if (n > 0) {
      v.send_to(from, reply.data(), n);
    }
    return;
  }
  if (answer_log_param(v, p, from, t_ns)) {
    return;
  }
  if (!v.uplink.try_push(Uplink{t_ns, p})) {
    v.crtp_queue_full.fetch_add(1, std::memory_order_relaxed);
  }
}

void LiveWorld::Impl::run_crtp(const std::stop_token& stop) {
  // One socket a vehicle, all in one poll (the array is built before the loop).
  std::vector<pollfd> fds;
  fds.reserve(vehicles.size());
  for (const auto& v : vehicles) {
    fds.push_back({v->crtp_fd, POLLIN, 0});
  }
  while (!stop.stop_requested()) {
    const int ready = poll(fds.data(), fds.size(), crtp_wait_ms());
    const std::int64_t now_ns = platform::now_ns();
    for (const auto& v : vehicles) {
      send_due_log(*v, now_ns);
    }
    if (ready <= 0) {
      continue;
    }
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if ((fds[k].revents & POLLIN) != 0) {
        receive_all(*vehicles[k]);
      }
    }
  }
}

void LiveWorld::Impl::receive_all(Vehicle& v) const {
  for (;;) {
    std::array<std::uint8_t, kDatagramBytes> buffer{};
    sockaddr_in from{};
    socklen_t from_size = sizeof from;
    const ssize_t n = recvfrom(v.crtp_fd, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                               reinterpret_cast<sockaddr*>(&from), &from_size);
    if (n < 0) {
      break;  // nothing more waiting (or an ICMP error of an earlier reply's peer)
    }
    const std::int64_t t_ns = platform::now_ns();
    v.crtp_in.fetch_add(1, std::memory_order_relaxed);
    v.crtp_last_ns.store(t_ns, std::memory_order_relaxed);
    if (n == 0 || static_cast<std::size_t>(n) > crtp::kMaxFrameBytes) {
      v.crtp_bad.fetch_add(1, std::memory_order_relaxed);  // empty or oversize: dropped
      continue;
    }
    answer(v, buffer.data(), static_cast<std::size_t>(n), from, t_ns);
  }
}

}  // namespace fbpf::world
