#include "drivers/radio/uri.hpp"

#include <cctype>
#include <charconv>
#include <cstdio>
#include <vector>

#include "core/common/uri_query.hpp"

namespace fbpf::drivers::radio {

namespace {

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end - start));
    if (end == std::string_view::npos) {
      return parts;
    }
    start = end + 1;
  }
}

template <class T>
bool parse_number(std::string_view text, T& out, int base = 10) {
  if (text.empty()) {
    return false;
  }
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out, base);
  return ec == std::errc() && end == text.data() + text.size();
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::toupper(static_cast<unsigned char>(a[i])) !=
        std::toupper(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::string upper(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return out;
}

// One query key of a radio URI applied to `r`, or the reason it cannot be.
Expected<void> apply_radio_option(const core::QueryParam& option, RadioUri& r) {
  const auto flag = [&](bool& out) -> Expected<void> {
    if (option.value != "0" && option.value != "1") {
      return make_error(option.key + ": expected 0 or 1, got \"" + option.value + "\"");
    }
    out = option.value == "1";
    return {};
  };
  if (option.key == "safelink") {
    return flag(r.safelink);
  }
  if (option.key == "autoping") {
    return flag(r.autoping);
  }
  if (option.key == "ackfilter") {
    bool on = true;
    if (auto ok = flag(on); !ok) {
      return ok;
    }
    if (!on) {
      return make_error("ackfilter=0 is not supported: fbpf never delivers empty acks");
    }
    return {};
  }
  if (option.key == "broadcast") {
    bool on = false;
    if (auto ok = flag(on); !ok) {
      return ok;
    }
    if (on) {
      return make_error(
          "broadcast=1 is not supported: a broadcast link has no acks (fbpf flies one vehicle a "
          "link)");
    }
    return {};
  }
  if (option.key == "rate_limit") {
    return make_error(
        "rate_limit is not supported: fbpf sends one setpoint a control period (100 Hz) and "
        "polls at [radio] poll_period_ms when idle");
  }
  return make_error("unknown option \"" + option.key +
                    "\" (known: safelink=0|1, autoping=0|1, ackfilter=1, broadcast=0)");
}

Expected<LinkUri> parse_radio(std::string_view uri, std::string_view rest) {
  RadioUri r;
  r.channel = kDefaultChannel;
  std::string_view query;
  if (const auto q = rest.find('?'); q != std::string_view::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  const auto parts = split(rest, '/');
  if (parts.size() > 4 || parts[0].empty()) {
    return make_error(std::string(uri) + ": expected radio://DONGLE[/CHANNEL[/RATE[/ADDRESS]]]");
  }
  if (parts[0] == "*") {
    r.dongle_index = kAnyDongle;
  } else if (!parse_number(parts[0], r.dongle_index)) {
    r.dongle_serial = upper(parts[0]);
    r.dongle_index = kAnyDongle;
  } else if (r.dongle_index < 0) {
    return make_error(std::string(uri) + ": dongle index must be >= 0");
  }
  if (parts.size() >= 2) {
    unsigned channel = 0;
    if (!parse_number(parts[1], channel) || channel > kMaxChannel) {
      return make_error(std::string(uri) + ": channel must be 0-125");
    }
    r.channel = static_cast<std::uint8_t>(channel);
  }
  if (parts.size() >= 3) {
    if (equals_ignoring_case(parts[2], "250K")) {
      r.datarate = Datarate::k250K;
    } else if (equals_ignoring_case(parts[2], "1M")) {
      r.datarate = Datarate::k1M;
    } else if (equals_ignoring_case(parts[2], "2M")) {
      r.datarate = Datarate::k2M;
    } else {
      return make_error(std::string(uri) + ": rate must be 250K, 1M or 2M");
    }
  }
  if (parts.size() == 4) {
    if (parts[3] == "*") {
      return make_error(std::string(uri) +
                        ": address \"*\" (sniffing every address) is not supported");
    }
    if (parts[3].size() > 10 || !parse_number(parts[3], r.address, 16)) {
      return make_error(std::string(uri) + ": address must be 1-10 hex digits (e.g. E7E7E7E7E7)");
    }
  }
  auto options = core::parse_uri_query(query);
  if (!options) {
    return make_error(std::string(uri) + ": " + options.error().message);
  }
  for (const core::QueryParam& option : *options) {
    if (auto ok = apply_radio_option(option, r); !ok) {
      return make_error(std::string(uri) + ": " + ok.error().message);
    }
  }
  return LinkUri{r};
}

Expected<LinkUri> parse_udp(std::string_view uri, std::string_view rest) {
  UdpUri u;
  if (const auto q = rest.find('?'); q != std::string_view::npos) {
    auto options = core::parse_uri_query(rest.substr(q + 1));
    if (!options) {
      return make_error(std::string(uri) + ": " + options.error().message);
    }
    for (const core::QueryParam& option : *options) {
      if (option.key != "handshake") {
        return make_error(std::string(uri) + ": unknown option \"" + option.key +
                          "\" (known: handshake=0|1)");
      }
      if (option.value != "0" && option.value != "1") {
        return make_error(std::string(uri) + ": handshake: expected 0 or 1, got \"" + option.value +
                          "\"");
      }
      u.handshake = option.value == "1";
    }
    rest = rest.substr(0, q);
  }
  if (rest.empty()) {
    return make_error(std::string(uri) + ": expected udp://HOST[:PORT]");
  }
  if (const auto colon = rest.rfind(':'); colon != std::string_view::npos) {
    unsigned port = 0;
    if (!parse_number(rest.substr(colon + 1), port) || port == 0 || port > 65535) {
      return make_error(std::string(uri) + ": port must be 1-65535");
    }
    u.port = static_cast<std::uint16_t>(port);
    rest = rest.substr(0, colon);
  }
  if (rest.empty()) {
    return make_error(std::string(uri) + ": missing host");
  }
  u.host = std::string(rest);
  return LinkUri{u};
}

}  // namespace

Expected<LinkUri> parse_link_uri(std::string_view uri) {
  constexpr std::string_view kRadio = "radio://";
  constexpr std::string_view kUdp = "udp://";
  if (uri.starts_with("usb://")) {
    return make_error(std::string(uri) +
                      ": a Crazyflie on a USB cable is not supported; use a Crazyradio "
                      "(radio://...) or CrazySim (udp://...)");
  }
  if (uri.starts_with(kRadio)) {
    return parse_radio(uri, uri.substr(kRadio.size()));
  }
  if (uri.starts_with(kUdp)) {
    return parse_udp(uri, uri.substr(kUdp.size()));
  }
  return make_error(std::string(uri) + ": unknown link URI (radio://... or udp://...)");
}

const char* to_string(Datarate rate) {
  switch (rate) {
    case Datarate::k250K:
      return "250K";
    case Datarate::k1M:
      return "1M";
    case Datarate::k2M:
      return "2M";
  }
  return "?";
}

std::string to_string(const LinkUri& uri) {
  if (const auto* u = std::get_if<UdpUri>(&uri)) {
    return "udp://" + u->host + ":" + std::to_string(u->port) +
           (u->handshake ? "?handshake=1" : "");
  }
  const auto& r = std::get<RadioUri>(uri);
  char address[16];
  std::snprintf(address, sizeof address, "%010llX", static_cast<unsigned long long>(r.address));
  std::string dongle = r.dongle_serial;
  if (dongle.empty()) {
    dongle = r.dongle_index == kAnyDongle ? "*" : std::to_string(r.dongle_index);
  }
  std::string query;
  if (!r.safelink) {
    query += "safelink=0";
  }
  if (!r.autoping) {
    query += std::string(query.empty() ? "" : "&") + "autoping=0";
  }
  return "radio://" + dongle + "/" + std::to_string(r.channel) + "/" + to_string(r.datarate) + "/" +
         address + (query.empty() ? "" : "?" + query);
}

}  // namespace fbpf::drivers::radio
