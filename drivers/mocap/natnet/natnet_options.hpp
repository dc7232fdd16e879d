// What the NatNet client needs to know: where Motive is, which interface and group to use,
// which rigid body to follow, the axis convention, and the protocol timings. Filled from the
// mocap URI (docs/design.md §3) and the [mocap] configuration table (config/fbpf.toml).
// Thread context: plain values.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/expected.hpp"
#include "core/common/units.hpp"
#include "core/proto/natnet/messages.hpp"
#include "core/proto/natnet/types.hpp"

namespace fbpf::drivers::mocap::natnet {

using core::proto::natnet::Version;

// Motive streams right-handed Y-up by default ("Up Axis" in its streaming settings); fbpf's
// world is right-handed Z-up. kYUp rotates every pose by +90° about X (see axis.hpp); kZUp
// passes poses through (Motive set to stream Z-up, as libmotioncapture expects).
enum class UpAxis : std::uint8_t { kYUp, kZUp };

inline constexpr std::uint16_t kDefaultCommandPort = 1510;
inline constexpr std::uint16_t kDefaultDataPort = 1511;
inline constexpr const char* kDefaultMulticastGroup = "239.255.42.99";

struct NatNetOptions {
  // Motive's IPv4 address, or its host name (resolved when the client starts: udp.hpp).
  std::string server_ip = "127.0.0.1";
  // IPv4 address of the local interface on the mocap network: the command socket binds to it
  // and the multicast group is joined on it (never INADDR_ANY, which picks the default route).
  std::string local_ip = "127.0.0.1";
  // Multicast group; unset: the server info's group, else 239.255.42.99.
  std::optional<std::string> multicast_group;
  bool unicast = false;
  std::uint16_t command_port = kDefaultCommandPort;
  // Data port; unset: the server info's port, else 1511.
  std::optional<std::uint16_t> data_port;
  // The rigid body to follow: its name in the model definitions, or its Streaming ID as a
  // number. Empty: the first rigid body of each frame.
  std::string body;
  // Bitstream version to parse with, overriding the server's (for servers that do not answer
  // the connect, or report a wrong version). Major 0: use the server info's.
  Version forced_version;
  UpAxis up_axis = UpAxis::kYUp;
  std::int64_t server_info_timeout_ns = 500 * core::kNsPerMs;  // per attempt
  int server_info_attempts = 4;
  std::int64_t keepalive_period_ns = core::kNsPerS;    // unicast only
  std::int64_t echo_period_ns = 250 * core::kNsPerMs;  // clock-sync exchanges; 0 = off
  std::int64_t malformed_log_interval_ns = core::kNsPerS;
  int receive_buffer_bytes = 1 << 20;  // SO_RCVBUF request (the kernel may cap it)
  core::proto::natnet::FrameCapacity capacity;
  core::proto::natnet::ModelCapacity model_capacity;
};

// Parses natnet://SERVER[:COMMAND_PORT]?local=IP&multicast=GROUP&unicast=0|1&body=NAME-OR-ID
// &data_port=N into `options` (keys absent from the URI leave their fields as they are). The
// query is percent-decoded (core/common/uri_query.hpp: `body=Rigid%20Body`; '+' is a plus).
// Unknown keys, bad addresses and bad numbers are errors naming the key.
[[nodiscard]] Expected<void> apply_natnet_uri(std::string_view uri, NatNetOptions& options);

// Checks the ranges of every field (the server is an IPv4 dotted quad or a host name, the other
// addresses dotted quads; the group is multicast).
[[nodiscard]] Expected<void> validate(const NatNetOptions& options);

// A host name as RFC 1123 §2.1 writes one: dot-separated labels of letters, digits and '-',
// 1..63 characters each, not starting or ending with '-'; 253 characters at most.
[[nodiscard]] bool is_host_name(std::string_view text);

// Parses a dotted-quad IPv4 address into host byte order.
[[nodiscard]] bool parse_ipv4(std::string_view text, std::uint32_t& out);

}  // namespace fbpf::drivers::mocap::natnet
