#include "drivers/mocap/natnet/capture_file.hpp"

#include <memory>

#include <pcap/pcap.h>

#include "core/common/units.hpp"

namespace fbpf::drivers::mocap::natnet {

namespace {

constexpr std::uint16_t kEtherTypeIpv4 = 0x0800;
constexpr std::uint16_t kEtherTypeVlan = 0x8100;
constexpr std::uint8_t kIpProtocolUdp = 17;
constexpr std::size_t kUdpHeaderBytes = 8;
constexpr std::uint32_t kBsdLoopbackAfInet = 2;

std::uint16_t be16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
std::uint32_t be32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | p[3];
}

// Where the IPv4 header starts in a frame of `link` type, or -1 when it is not IPv4.
long ipv4_offset(int link, const std::uint8_t* data, std::size_t size) {
  switch (link) {
    case DLT_EN10MB: {
      std::size_t at = 12;
      if (size < at + 2) {
        return -1;
      }
      std::uint16_t type = be16(data + at);
      while (type == kEtherTypeVlan && size >= at + 6) {
        at += 4;
        type = be16(data + at);
      }
      return type == kEtherTypeIpv4 ? static_cast<long>(at + 2) : -1;
    }
    case DLT_LINUX_SLL:
      return size >= 16 && be16(data + 14) == kEtherTypeIpv4 ? 16 : -1;
    case DLT_LINUX_SLL2:
      return size >= 20 && be16(data) == kEtherTypeIpv4 ? 20 : -1;
    case DLT_RAW:
    case DLT_IPV4:
      return 0;
    case DLT_NULL:
    case DLT_LOOP: {
      if (size < 4) {
        return -1;
      }
      // DLT_NULL is host-endian; accept either order.
      const std::uint32_t family = be32(data);
      const bool inet = family == kBsdLoopbackAfInet || family == (kBsdLoopbackAfInet << 24);
      return inet ? 4 : -1;
    }
    default:
      return -1;
  }
}

}  // namespace

std::string ipv4_to_string(std::uint32_t ip) {
  return std::to_string(ip >> 24) + '.' + std::to_string((ip >> 16) & 0xFFU) + '.' +
         std::to_string((ip >> 8) & 0xFFU) + '.' + std::to_string(ip & 0xFFU);
}

Expected<CaptureStats> read_udp_capture(
    const std::string& path, const std::function<void(const UdpDatagram&)>& on_datagram) {
  char message[PCAP_ERRBUF_SIZE] = {0};
  std::unique_ptr<pcap_t, decltype(&pcap_close)> pcap(
      pcap_open_offline_with_tstamp_precision(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, message),
      &pcap_close);
  if (!pcap) {
    return make_error(path + ": " + message);
  }
  const int link = pcap_datalink(pcap.get());
  if (link != DLT_EN10MB && link != DLT_LINUX_SLL && link != DLT_LINUX_SLL2 && link != DLT_RAW &&
      link != DLT_IPV4 && link != DLT_NULL && link != DLT_LOOP) {
    return make_error(path + ": unsupported link type " +
                      std::string(pcap_datalink_val_to_name(link) ? pcap_datalink_val_to_name(link)
                                                                  : std::to_string(link)));
  }
  CaptureStats stats;
  pcap_pkthdr* header = nullptr;
  const std::uint8_t* data = nullptr;
  int status = 0;
  while ((status = pcap_next_ex(pcap.get(), &header, &data)) == 1) {
    ++stats.packets;
    const std::size_t size = header->caplen;
    const long ip_at = ipv4_offset(link, data, size);
    if (ip_at < 0 || size < static_cast<std::size_t>(ip_at) + 20 || (data[ip_at] >> 4) != 4) {
      ++stats.skipped;
      continue;
    }
    const std::uint8_t* ip = data + ip_at;
    const std::size_t ip_header = static_cast<std::size_t>(ip[0] & 0x0F) * 4;
    const std::size_t ip_total = be16(ip + 2);
    const std::uint16_t fragment = be16(ip + 6);
    const bool fragmented = (fragment & 0x3FFFU) != 0;  // more-fragments flag or an offset
    if (ip[9] != kIpProtocolUdp || fragmented || ip_header < 20 || ip_total < ip_header ||
        static_cast<std::size_t>(ip_at) + ip_total > size) {
      ++stats.skipped;
      continue;
    }
    const std::uint8_t* udp = ip + ip_header;
    const std::size_t udp_bytes = ip_total - ip_header;
    if (udp_bytes < kUdpHeaderBytes || be16(udp + 4) > udp_bytes ||
        be16(udp + 4) < kUdpHeaderBytes) {
      ++stats.skipped;
      continue;
    }
    ++stats.udp;
    UdpDatagram datagram;
    datagram.t_ns = static_cast<std::int64_t>(header->ts.tv_sec) * core::kNsPerS +
                    static_cast<std::int64_t>(header->ts.tv_usec);  // nanoseconds (precision)
    datagram.source_ip = be32(ip + 12);
    datagram.destination_ip = be32(ip + 16);
    datagram.source_port = be16(udp);
    datagram.destination_port = be16(udp + 2);
    datagram.payload = {udp + kUdpHeaderBytes,
                        static_cast<std::size_t>(be16(udp + 4)) - kUdpHeaderBytes};
    on_datagram(datagram);
  }
  if (status == PCAP_ERROR) {
    return make_error(path + ": " + pcap_geterr(pcap.get()));
  }
  return stats;
}

}  // namespace fbpf::drivers::mocap::natnet
