// Reads the UDP datagrams of a pcap or pcapng capture file (libpcap reads both), in order.
// Link types: Ethernet (with 802.1Q tags), Linux cooked (SLL, SLL2), raw IPv4, BSD loopback.
// IPv4 only. Fragmented datagrams (NatNet frames and model definitions above the MTU) are
// reassembled as RFC 791 §3.2 describes, keyed by source, destination, protocol and
// identification, from fragments in any order; a datagram is delivered, stamped with the time of
// the fragment that completed it, once every byte up to its last fragment has arrived.
// Fragments that overlap, run past 65535 bytes or leave a hole before the last are malformed
// (the datagram is dropped, counted); datagrams still missing a fragment at the end of the file,
// or pushed out by kMaxPendingDatagrams newer ones, are counted as incomplete.
// Thread context: thread-bound (tools and tests).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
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
  std::uint64_t udp = 0;          // datagrams delivered, reassembled ones included
  std::uint64_t skipped = 0;      // not IPv4 UDP, or cut short by the snap length
  std::uint64_t fragments = 0;    // IPv4 fragments of UDP datagrams read
  std::uint64_t reassembled = 0;  // datagrams delivered from fragments
  std::uint64_t malformed = 0;    // fragmented datagrams dropped for a bad fragment
  std::uint64_t incomplete = 0;   // fragmented datagrams never completed
};

// Fragmented datagrams held at once while their other fragments are awaited; the oldest is
// dropped (incomplete) to make room.
inline constexpr std::size_t kMaxPendingDatagrams = 64;

// Calls `on_datagram` for each UDP datagram of the file. An unreadable file or an unsupported
// link type is an error.
[[nodiscard]] Expected<CaptureStats> read_udp_capture(
    const std::string& path, const std::function<void(const UdpDatagram&)>& on_datagram);

// The same from an open stream (a capture in memory through fmemopen(3): the fuzz target), named
// `name` in errors. Closes `file`, whatever happens.
[[nodiscard]] Expected<CaptureStats> read_udp_capture(
    std::FILE* file, const std::string& name,
    const std::function<void(const UdpDatagram&)>& on_datagram);

// "a.b.c.d" of a host-order IPv4 address.
[[nodiscard]] std::string ipv4_to_string(std::uint32_t ip);

}  // namespace fbpf::drivers::mocap::natnet
