// Writes classic pcap captures (libpcap's file format: a 24-byte global header, then a 16-byte
// record header per packet) of Ethernet frames carrying IPv4 UDP, whole or split into IPv4
// fragments as a host sends a datagram above the MTU (RFC 791 §3.2): the capture tests build
// the traffic they read. Checksums are left zero (readers of captures do not check them).
// Thread context: thread-bound (tests).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace fbpf::test {

using Bytes = std::vector<std::uint8_t>;

inline void put_be16(Bytes& out, std::size_t at, std::uint16_t v) {
  out[at] = static_cast<std::uint8_t>(v >> 8);
  out[at + 1] = static_cast<std::uint8_t>(v);
}

inline void put_le32(Bytes& out, std::uint32_t v) {
  for (unsigned i = 0; i < 4; ++i) {
    out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
}

// A UDP datagram (header and payload) between two ports.
inline Bytes udp_datagram(std::uint16_t source_port, std::uint16_t destination_port,
                          const Bytes& payload) {
  Bytes udp(8, 0);
  put_be16(udp, 0, source_port);
  put_be16(udp, 2, destination_port);
  put_be16(udp, 4, static_cast<std::uint16_t>(8 + payload.size()));
  udp.insert(udp.end(), payload.begin(), payload.end());
  return udp;
}

// An Ethernet frame with an IPv4 header (no options) around `ip_payload`, the bytes at
// `offset_bytes` of the datagram whose identification is `id`; `more` sets more-fragments.
inline Bytes ipv4_frame(std::uint16_t id, std::size_t offset_bytes, bool more,
                        const std::uint8_t* ip_payload, std::size_t bytes,
                        std::uint32_t source_ip = 0xC0A80064,         // 192.168.0.100
                        std::uint32_t destination_ip = 0xEFFF2A63) {  // 239.255.42.99
  Bytes frame(14 + 20, 0);
  put_be16(frame, 12, 0x0800);
  frame[14] = 0x45;
  put_be16(frame, 16, static_cast<std::uint16_t>(20 + bytes));
  put_be16(frame, 18, id);
  put_be16(frame, 20, static_cast<std::uint16_t>((more ? 0x2000 : 0) | (offset_bytes / 8)));
  frame[22] = 64;  // TTL
  frame[23] = 17;  // UDP
  for (std::size_t i = 0; i < 4; ++i) {
    frame[26 + i] = static_cast<std::uint8_t>(source_ip >> (24 - 8 * i));
    frame[30 + i] = static_cast<std::uint8_t>(destination_ip >> (24 - 8 * i));
  }
  frame.insert(frame.end(), ip_payload, ip_payload + bytes);
  return frame;
}

// The fragments a host sends for `udp` (a whole UDP datagram) over a link of `mtu` bytes:
// each carries at most mtu - 20 bytes, a multiple of 8 but for the last. Whole when it fits.
inline std::vector<Bytes> fragment(std::uint16_t id, const Bytes& udp, std::size_t mtu = 1500) {
  const std::size_t per_fragment = (mtu - 20) / 8 * 8;
  std::vector<Bytes> frames;
  for (std::size_t at = 0; at == 0 || at < udp.size(); at += per_fragment) {
    const std::size_t n = std::min(per_fragment, udp.size() - at);
    frames.push_back(ipv4_frame(id, at, at + n < udp.size(), udp.data() + at, n));
  }
  return frames;
}

// A pcap file (microsecond stamps, Ethernet) of `frames`, one record each, 1 ms apart.
inline bool write_pcap(const std::string& path, const std::vector<Bytes>& frames) {
  Bytes file;
  put_le32(file, 0xA1B2C3D4);
  file.push_back(2);  // version 2.4
  file.push_back(0);
  file.push_back(4);
  file.push_back(0);
  put_le32(file, 0);       // thiszone
  put_le32(file, 0);       // sigfigs
  put_le32(file, 262144);  // snaplen
  put_le32(file, 1);       // LINKTYPE_ETHERNET
  std::uint32_t t_us = 0;
  for (const Bytes& frame : frames) {
    put_le32(file, 1700000000);
    put_le32(file, t_us += 1000);
    put_le32(file, static_cast<std::uint32_t>(frame.size()));
    put_le32(file, static_cast<std::uint32_t>(frame.size()));
    file.insert(file.end(), frame.begin(), frame.end());
  }
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
  return static_cast<bool>(out);
}

}  // namespace fbpf::test
