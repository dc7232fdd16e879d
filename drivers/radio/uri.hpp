// Link URIs (docs/design.md §3): `radio://N/CH/RATE/ADDR[?safelink=0|1]` as cflib writes them (N is
// the dongle's index among the Crazyradios found, or its USB serial; RATE 250K, 1M or 2M; ADDR
// 10 hex digits, optional), and `udp://HOST[:PORT]` (default port 19850, CrazySim and cflib).
// The query follows core/common/uri_query.hpp (percent-decoded); unknown keys are errors.
// Thread context: any (start-up and tools; allocates).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

#include "core/common/expected.hpp"

namespace fbpf::drivers::radio {

enum class Datarate : std::uint8_t { k250K = 0, k1M = 1, k2M = 2 };

inline constexpr std::uint64_t kDefaultAddress = 0xE7E7E7E7E7;
inline constexpr std::uint16_t kDefaultUdpPort = 19850;
inline constexpr std::uint8_t kMaxChannel = 125;

struct RadioUri {
  // Exactly one of the two selects the dongle: an index (0 = the first found) or a serial.
  int dongle_index = 0;
  std::string dongle_serial;
  std::uint8_t channel = 80;
  Datarate datarate = Datarate::k2M;
  std::uint64_t address = kDefaultAddress;  // 40 bits
  bool safelink = true;
};

struct UdpUri {
  std::string host = "127.0.0.1";
  std::uint16_t port = kDefaultUdpPort;
};

using LinkUri = std::variant<RadioUri, UdpUri>;

[[nodiscard]] Expected<LinkUri> parse_link_uri(std::string_view uri);
[[nodiscard]] std::string to_string(const LinkUri& uri);
[[nodiscard]] const char* to_string(Datarate rate);

}  // namespace fbpf::drivers::radio
