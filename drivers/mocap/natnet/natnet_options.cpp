#include "drivers/mocap/natnet/natnet_options.hpp"

#include <charconv>
#include <string>

#include "core/common/range_error.hpp"
#include "core/common/uri_query.hpp"

namespace fbpf::drivers::mocap::natnet {

namespace {

bool parse_port(std::string_view text, std::uint16_t& out) {
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value == 0 || value > 65535) {
    return false;
  }
  out = static_cast<std::uint16_t>(value);
  return true;
}

}  // namespace

bool parse_ipv4(std::string_view text, std::uint32_t& out) {
  std::uint32_t ip = 0;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (int part = 0; part < 4; ++part) {
    if (part > 0) {
      if (p == end || *p != '.') {
        return false;
      }
      ++p;
    }
    unsigned value = 0;
    const auto [next, ec] = std::from_chars(p, end, value);
    if (ec != std::errc() || value > 255 || next - p > 3) {
      return false;
    }
    ip = (ip << 8) | value;
    p = next;
  }
  if (p != end) {
    return false;
  }
  out = ip;
  return true;
}

bool is_host_name(std::string_view text) {
  constexpr std::size_t kMaxNameChars = 253;
  constexpr std::size_t kMaxLabelChars = 63;
  if (text.empty() || text.size() > kMaxNameChars) {
    return false;
  }
  std::size_t label = 0;
  char previous = '.';
  for (const char c : text) {
    if (c == '.') {
      if (label == 0 || previous == '-') {
        return false;
      }
      label = 0;
    } else {
      const bool alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
      if (!(alnum || (c == '-' && label > 0)) || ++label > kMaxLabelChars) {
        return false;
      }
    }
    previous = c;
  }
  return previous != '-';
}

Expected<void> apply_natnet_uri(std::string_view uri, NatNetOptions& options) {
  constexpr std::string_view kScheme = "natnet://";
  if (uri.substr(0, kScheme.size()) != kScheme) {
    return make_error("mocap URI must start with natnet://, got \"" + std::string(uri) + "\"",
                      "uri");
  }
  std::string_view rest = uri.substr(kScheme.size());
  const std::size_t query_at = rest.find('?');
  std::string_view authority = rest.substr(0, query_at);
  std::string_view query = query_at == std::string_view::npos ? "" : rest.substr(query_at + 1);
  if (!authority.empty() && authority.back() == '/') {
    authority.remove_suffix(1);
  }
  if (!authority.empty()) {
    const std::size_t colon = authority.find(':');
    const std::string_view host = authority.substr(0, colon);
    std::uint32_t ip = 0;
    if (!parse_ipv4(host, ip) && !is_host_name(host)) {
      return make_error("mocap URI: server must be an IPv4 address or a host name, got \"" +
                            std::string(host) + "\"",
                        "uri");
    }
    options.server_ip = std::string(host);
    if (colon != std::string_view::npos &&
        !parse_port(authority.substr(colon + 1), options.command_port)) {
      return make_error("mocap URI: bad command port in \"" + std::string(authority) + "\"", "uri");
    }
  }
  auto params = core::parse_uri_query(query);
  if (!params) {
    return make_error("mocap URI: " + params.error().message, "uri");
  }
  for (const auto& [key, value] : *params) {
    const std::string where = "mocap URI: " + key + ": ";
    std::uint32_t ip = 0;
    if (key == "local") {
      if (!parse_ipv4(value, ip)) {
        return make_error(where + "expected an IPv4 address, got \"" + value + "\"", "uri");
      }
      options.local_ip = value;
    } else if (key == "multicast") {
      if (!parse_ipv4(value, ip) || (ip >> 28) != 0xE) {
        return make_error(
            where + "expected an IPv4 multicast group (224.0.0.0/4), got \"" + value + "\"", "uri");
      }
      options.multicast_group = value;
    } else if (key == "unicast") {
      if (value != "0" && value != "1") {
        return make_error(where + "expected 0 or 1, got \"" + value + "\"", "uri");
      }
      options.unicast = value == "1";
    } else if (key == "body") {
      options.body = value;
    } else if (key == "data_port") {
      std::uint16_t port = 0;
      if (!parse_port(value, port)) {
        return make_error(where + "expected a port 1..65535, got \"" + value + "\"", "uri");
      }
      options.data_port = port;
    } else {
      return make_error(where + "unknown key (known: local, multicast, unicast, body, data_port)",
                        "uri");
    }
  }
  return {};
}

Expected<void> validate(const NatNetOptions& o) {
  std::uint32_t ip = 0;
  if (!parse_ipv4(o.server_ip, ip) && !is_host_name(o.server_ip)) {
    return make_error(
        "server: expected an IPv4 address or a host name, got \"" + o.server_ip + "\"", "uri");
  }
  if (!parse_ipv4(o.local_ip, ip) || ip == 0) {
    return make_error("local: expected the IPv4 address of an interface (not 0.0.0.0), got \"" +
                          o.local_ip + "\"",
                      "uri");
  }
  if (o.multicast_group && (!parse_ipv4(*o.multicast_group, ip) || (ip >> 28) != 0xE)) {
    return make_error("multicast: not an IPv4 multicast group: \"" + *o.multicast_group + "\"",
                      "uri");
  }
  if (o.forced_version.known() && !o.forced_version.at_least(2, 0)) {
    return make_error("natnet_version: fbpf parses NatNet 2.0 and later", "natnet_version");
  }
  // Durations are checked in the configuration's milliseconds.
  const auto ms = [](std::int64_t ns) { return static_cast<double>(ns) / 1e6; };
  const auto in = [](double min, double max) { return Interval{.min = min, .max = max}; };
  for (auto ok : {
           check_range("server_info_timeout_ms", ms(o.server_info_timeout_ns), in(1, 60'000)),
           check_range("server_info_attempts", o.server_info_attempts, in(1, 100)),
           check_range("keepalive_period_ms", ms(o.keepalive_period_ns), in(10, 60'000)),
           check_range("echo_period_ms", ms(o.echo_period_ns), in(0, 60'000)),
           check_range("malformed_log_interval_ms", ms(o.malformed_log_interval_ns),
                       in(0, 3'600'000)),
           check_range("receive_buffer_bytes", o.receive_buffer_bytes, in(65'536, 64 << 20)),
           check_range("max_rigid_bodies", static_cast<double>(o.capacity.rigid_bodies),
                       in(1, 1024)),
           check_range("max_markers", static_cast<double>(o.capacity.markers), in(0, 65'536)),
           check_range("max_model_rigid_bodies", static_cast<double>(o.model_capacity.rigid_bodies),
                       in(1, 4096)),
       }) {
    if (!ok) return ok;
  }
  return {};
}

}  // namespace fbpf::drivers::mocap::natnet
