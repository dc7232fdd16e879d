// Link URIs (docs/crtp.md §9): `radio://DONGLE[/CHANNEL[/RATE[/ADDRESS]]][?KEY=VALUE&...]` as
// Bitcraze's crazyflie-lib-python (cflib) and crazyflie-link-cpp (Crazyswarm2) write them, and
// `udp://HOST[:PORT]` (default port 19850, CrazySim and cflib).
//   DONGLE   the Crazyradio's index among those found (0 = the first), `*` for the first one that
//            is free (link-cpp), or its USB serial (cflib; compared without case)
//   CHANNEL  0-125; left off: 2 (cflib's default)
//   RATE     250K, 1M or 2M, either case; left off: 2M
//   ADDRESS  1-10 hex digits, either case, zero-padded on the left as cflib does; left off:
//            E7E7E7E7E7. `*` (link-cpp's sniffing) is refused.
//   keys     safelink=0|1 (default 1), autoping=0|1 (default 1: null packets poll for the
//            downlink when nothing else is sent), ackfilter=1 (empty acks are never delivered;
//            0 is refused), broadcast=0 (1 is refused: no acks, nothing to poll), rate_limit=N
//            (cflib's packets per second: refused, the daemon sends at its control rate).
// `udp://HOST[:PORT][?handshake=0|1]`: see UdpUri.
// `usb://N` (a Crazyflie on a USB cable) is refused with a message saying so.
// The query follows core/common/uri_query.hpp (percent-decoded); unknown keys are errors naming
// the key. Thread context: any (start-up and tools; allocates).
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

inline constexpr std::uint8_t kDefaultChannel = 2;  // cflib's, for `radio://0` alone
inline constexpr int kAnyDongle = -1;               // `radio://*/...`

struct RadioUri {
  // The dongle: its index (0 = the first found; kAnyDongle = the first free one), unless a
  // serial is given (then dongle_index is ignored).
  int dongle_index = 0;
  std::string dongle_serial;
  std::uint8_t channel = 80;
  Datarate datarate = Datarate::k2M;
  std::uint64_t address = kDefaultAddress;  // 40 bits
  bool safelink = true;
  bool autoping = true;  // poll with null packets when idle
};

struct UdpUri {
  std::string host = "127.0.0.1";
  std::uint16_t port = kDefaultUdpPort;
  // `?handshake=1`: CrazySim's older Gazebo plugin, which forwards nothing until the client
  // sends a lone 0xF3 and takes a lone 0xF4 as its disconnect. Off: the current cflib
  // convention (no handshake; a lone 0xFF is the scan probe).
  bool handshake = false;
};

using LinkUri = std::variant<RadioUri, UdpUri>;

[[nodiscard]] Expected<LinkUri> parse_link_uri(std::string_view uri);
[[nodiscard]] std::string to_string(const LinkUri& uri);
[[nodiscard]] const char* to_string(Datarate rate);

}  // namespace fbpf::drivers::radio
