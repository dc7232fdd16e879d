#include "drivers/radio/open_link.hpp"

#include "drivers/radio/udp_link.hpp"
#include "drivers/radio/uri.hpp"

namespace fbpf::drivers::radio {

Expected<std::unique_ptr<Link>> open_link(std::string_view uri, const LinkOptions& options,
                                          std::int64_t now_ns) {
  auto parsed = parse_link_uri(uri);
  if (!parsed) {
    return Unexpected(parsed.error());
  }
  if (const auto* udp = std::get_if<UdpUri>(&*parsed)) {
    auto link = UdpLink::open(*udp);
    if (!link) {
      return Unexpected(link.error());
    }
    return std::unique_ptr<Link>(std::move(*link));
  }
  RadioLinkOptions radio;
  radio.uri = std::get<RadioUri>(*parsed);
  radio.power = options.power;
  radio.arc = options.arc;
  radio.ard = options.ard;
  radio.timeouts = options.timeouts;
  radio.reopen_period_ns = options.reopen_period_ns;
  auto link = RadioLink::open(radio, now_ns);
  if (!link) {
    return Unexpected(link.error());
  }
  return std::unique_ptr<Link>(std::move(*link));
}

}  // namespace fbpf::drivers::radio
