// Reads the UDP datagrams of a pcap or pcapng capture file (libpcap reads both), in order.
// Link types: Ethernet (with 802.1Q tags), Linux cooked (SLL, SLL2), raw IPv4, BSD loopback.
// IPv4 only; IP fragments other than the first cannot be reassembled and are reported as
// skipped. Thread context: thread-bound (tools and tests).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>

#include "core/common/expected.hpp"

namespace fbpf::drivers::mocap::natnet {

struct UdpDatagram {
  std::int64_t t_ns = 0;        // capture time, nanoseconds since the Unix epoch
  std::uint32_t source_ip = 0;  // host byte order
  std::uint16_t source_port = 0;
  std::uint32_t destination_ip = 0;  // host byte order
  std::uint16_t destination_port = 0;
  std::span<const std::uint8_t> payload;  // valid during the callback only
};

struct CaptureStats {
  std::uint64_t packets = 0;
  std::uint64_t udp = 0;
  std::uint64_t skipped = 0;  // not IPv4 UDP, fragments, or cut short by the snap length
};

// Calls `on_datagram` for each UDP datagram of the file. An unreadable file or an unsupported
// link type is an error.
[[nodiscard]] Expected<CaptureStats> read_udp_capture(
    const std::string& path, const std::function<void(const UdpDatagram&)>& on_datagram);

// "a.b.c.d" of a host-order IPv4 address.
[[nodiscard]] std::string ipv4_to_string(std::uint32_t ip);

}  // namespace fbpf::drivers::mocap::natnet
