#include "drivers/mocap/natnet/capture_file.hpp"

#include <algorithm>
#include <deque>
#include <map>
#include <memory>
#include <tuple>
#include <utility>
#include <vector>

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

constexpr std::size_t kMaxIpv4DatagramBytes = 65535;
constexpr std::size_t kFragmentUnitBytes = 8;  // fragment offsets count 8-byte units
constexpr std::uint16_t kMoreFragments = 0x2000;
constexpr std::uint16_t kOffsetMask = 0x1FFF;

// The UDP datagram in `udp` (header and payload, `bytes` long): false when its length field
// does not fit.
bool deliver_udp(const std::uint8_t* udp, std::size_t bytes, std::int64_t t_ns,
                 std::uint32_t source_ip, std::uint32_t destination_ip,
                 const std::function<void(const UdpDatagram&)>& on_datagram) {
  if (bytes < kUdpHeaderBytes || be16(udp + 4) > bytes || be16(udp + 4) < kUdpHeaderBytes) {
    return false;
  }
  UdpDatagram datagram;
  datagram.t_ns = t_ns;
  datagram.source_ip = source_ip;
  datagram.destination_ip = destination_ip;
  datagram.source_port = be16(udp);
  datagram.destination_port = be16(udp + 2);
  datagram.payload = {udp + kUdpHeaderBytes,
                      static_cast<std::size_t>(be16(udp + 4)) - kUdpHeaderBytes};
  on_datagram(datagram);
  return true;
}

// RFC 791 §3.2's reassembly: one buffer per (source, destination, protocol, identification),
// the byte ranges received, and the length once the last fragment (more-fragments clear) is in.
class Reassembler {
 public:
  struct Fragment {
    std::uint32_t source_ip = 0;
    std::uint32_t destination_ip = 0;
    std::uint16_t id = 0;
    std::size_t offset = 0;  // bytes
    bool more = false;
    std::span<const std::uint8_t> data;
  };

  // Adds a fragment; returns the whole IP payload when this one completed it (valid until the
  // next call), an empty span otherwise.
  std::span<const std::uint8_t> add(const Fragment& f, CaptureStats& stats) {
    const Key key{f.source_ip, f.destination_ip, f.id};
    auto it = pending_.find(key);
    if (it == pending_.end()) {
      if (std::find(dropped_.begin(), dropped_.end(), key) != dropped_.end()) {
        return {};  // a fragment of a datagram already judged malformed
      }
      if (pending_.size() >= kMaxPendingDatagrams) {
        evict_oldest(stats);
      }
      it = pending_.emplace(key, Pending{.arrival = next_arrival_++}).first;
    }
    Pending& p = it->second;
    const std::size_t end = f.offset + f.data.size();
    const bool bad_size = end > kMaxIpv4DatagramBytes - kMinIpv4HeaderBytes ||
                          (f.more && f.data.size() % kFragmentUnitBytes != 0) ||
                          (f.more && f.data.empty());
    const bool bad_end = !f.more && p.total != 0 && end != p.total;
    const bool past_end = p.total != 0 && end > p.total;
    bool overlap = false;
    for (const auto& [from, to] : p.ranges) {
      overlap = overlap || (f.offset < to && from < end);
    }
    if (bad_size || bad_end || past_end || overlap || (!f.more && end < p.covered_end())) {
      ++stats.malformed;
      drop(it);
      return {};
    }
    if (p.bytes.size() < end) {
      p.bytes.resize(end);
    }
    std::copy(f.data.begin(), f.data.end(), p.bytes.begin() + static_cast<long>(f.offset));
    p.ranges.emplace_back(f.offset, end);
    if (!f.more) {
      p.total = end;
    }
    if (p.total == 0 || !p.complete()) {
      return {};
    }
    done_ = std::move(p.bytes);
    pending_.erase(it);
    ++stats.reassembled;
    return done_;
  }

  // At the end of the capture: what is still waiting will never complete.
  void finish(CaptureStats& stats) {
    stats.incomplete += pending_.size();
    pending_.clear();
  }

 private:
  static constexpr std::size_t kMinIpv4HeaderBytes = 20;
  using Key = std::tuple<std::uint32_t, std::uint32_t, std::uint16_t>;
  struct Pending {
    std::uint64_t arrival = 0;
    std::vector<std::uint8_t> bytes;
    std::vector<std::pair<std::size_t, std::size_t>> ranges;  // [from, to) received
    std::size_t total = 0;                                    // 0 until the last fragment
    [[nodiscard]] std::size_t covered_end() const {
      std::size_t end = 0;
      for (const auto& range : ranges) {
        end = std::max(end, range.second);
      }
      return end;
    }
    [[nodiscard]] bool complete() {
      std::sort(ranges.begin(), ranges.end());
      std::size_t reached = 0;
      for (const auto& [from, to] : ranges) {
        if (from != reached) {
          return false;
        }
        reached = to;
      }
      return reached == total;
    }
  };

  // The key is remembered (the newest kMaxPendingDatagrams) so that the datagram's other
  // fragments are not taken for a new one.
  void drop(std::map<Key, Pending>::iterator it) {
    if (dropped_.size() >= kMaxPendingDatagrams) {
      dropped_.pop_front();
    }
    dropped_.push_back(it->first);
    pending_.erase(it);
  }

  void evict_oldest(CaptureStats& stats) {
    auto oldest = std::min_element(
        pending_.begin(), pending_.end(),
        [](const auto& a, const auto& b) { return a.second.arrival < b.second.arrival; });
    ++stats.incomplete;
    pending_.erase(oldest);
  }

  std::map<Key, Pending> pending_;
  std::deque<Key> dropped_;
  std::uint64_t next_arrival_ = 0;
  std::vector<std::uint8_t> done_;
};

}  // namespace

std::string ipv4_to_string(std::uint32_t ip) {
  return std::to_string(ip >> 24) + '.' + std::to_string((ip >> 16) & 0xFFU) + '.' +
         std::to_string((ip >> 8) & 0xFFU) + '.' + std::to_string(ip & 0xFFU);
}

namespace {

using Pcap = std::unique_ptr<pcap_t, decltype(&pcap_close)>;

Expected<CaptureStats> read_opened(Pcap pcap, const std::string& path,
                                   const std::function<void(const UdpDatagram&)>& on_datagram) {
  const int link = pcap_datalink(pcap.get());
  if (link != DLT_EN10MB && link != DLT_LINUX_SLL && link != DLT_LINUX_SLL2 && link != DLT_RAW &&
      link != DLT_IPV4 && link != DLT_NULL && link != DLT_LOOP) {
    return make_error(path + ": unsupported link type " +
                      std::string(pcap_datalink_val_to_name(link) ? pcap_datalink_val_to_name(link)
                                                                  : std::to_string(link)));
  }
  CaptureStats stats;
  Reassembler reassembler;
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
    if (ip[9] != kIpProtocolUdp || ip_header < 20 || ip_total < ip_header ||
        static_cast<std::size_t>(ip_at) + ip_total > size) {
      ++stats.skipped;
      continue;
    }
    const std::int64_t t_ns = static_cast<std::int64_t>(header->ts.tv_sec) * core::kNsPerS +
                              static_cast<std::int64_t>(header->ts.tv_usec);  // ns (precision)
    const std::uint32_t source_ip = be32(ip + 12);
    const std::uint32_t destination_ip = be32(ip + 16);
    const std::span<const std::uint8_t> ip_payload(ip + ip_header, ip_total - ip_header);
    std::span<const std::uint8_t> udp = ip_payload;
    if ((fragment & (kMoreFragments | kOffsetMask)) != 0) {
      ++stats.fragments;
      udp = reassembler.add(
          {.source_ip = source_ip,
           .destination_ip = destination_ip,
           .id = be16(ip + 4),
           .offset = static_cast<std::size_t>(fragment & kOffsetMask) * kFragmentUnitBytes,
           .more = (fragment & kMoreFragments) != 0,
           .data = ip_payload},
          stats);
      if (udp.empty()) {
        continue;
      }
    }
    if (!deliver_udp(udp.data(), udp.size(), t_ns, source_ip, destination_ip, on_datagram)) {
      ++stats.skipped;
      continue;
    }
    ++stats.udp;
  }
  reassembler.finish(stats);
  if (status == PCAP_ERROR) {
    return make_error(path + ": " + pcap_geterr(pcap.get()));
  }
  return stats;
}

}  // namespace

Expected<CaptureStats> read_udp_capture(
    const std::string& path, const std::function<void(const UdpDatagram&)>& on_datagram) {
  char message[PCAP_ERRBUF_SIZE] = {0};
  Pcap pcap(
      pcap_open_offline_with_tstamp_precision(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, message),
      &pcap_close);
  if (!pcap) {
    return make_error(path + ": " + message);
  }
  return read_opened(std::move(pcap), path, on_datagram);
}

Expected<CaptureStats> read_udp_capture(
    std::FILE* file, const std::string& name,
    const std::function<void(const UdpDatagram&)>& on_datagram) {
  char message[PCAP_ERRBUF_SIZE] = {0};
  // libpcap owns the stream once it opened it (pcap_close closes it).
  Pcap pcap(pcap_fopen_offline_with_tstamp_precision(file, PCAP_TSTAMP_PRECISION_NANO, message),
            &pcap_close);
  if (!pcap) {
    std::fclose(file);
    return make_error(name + ": " + message);
  }
  return read_opened(std::move(pcap), name, on_datagram);
}

}  // namespace fbpf::drivers::mocap::natnet
