// Opens the link a URI names: radio:// → RadioLink (Crazyradio over libusb), udp:// → UdpLink.
// Thread context: any (start-up and tools; allocates).
#pragma once

#include <memory>
#include <string_view>

#include "core/common/expected.hpp"
#include "drivers/radio/link.hpp"
#include "drivers/radio/radio_link.hpp"

namespace fbpf::drivers::radio {

// Radio settings beyond the URI (the [radio] configuration table).
struct LinkOptions {
  std::uint8_t power = 3;
  std::uint8_t arc = 3;
  std::uint8_t ard = 0xA0;
  UsbTimeouts timeouts;
  std::int64_t reopen_period_ns = 500'000'000;
};

[[nodiscard]] Expected<std::unique_ptr<Link>> open_link(std::string_view uri,
                                                        const LinkOptions& options,
                                                        std::int64_t now_ns);

}  // namespace fbpf::drivers::radio
