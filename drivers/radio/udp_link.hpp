// CRTP over UDP (docs/crtp.md §5): one datagram = one CRTP packet (header + 0..30 bytes),
// no acks, no safelink, no polling, as cflib's current udp driver and CrazySim speak it. With
// `?handshake=1` (CrazySim's older Gazebo plugin) a lone 0xF3 is sent on open and a lone 0xF4
// on close; both are also CRTP packets a firmware ignores (a null packet, an empty echo).
// Thread context: thread-bound. exchange() and receive() do not allocate; open() resolves the
// host (allocates).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/common/expected.hpp"
#include "drivers/radio/link.hpp"
#include "drivers/radio/uri.hpp"

namespace fbpf::drivers::radio {

class UdpLink final : public Link {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<UdpLink>> open(const UdpUri& uri);
  ~UdpLink() override;
  UdpLink(const UdpLink&) = delete;
  UdpLink& operator=(const UdpLink&) = delete;

  // Sends the datagram, then takes one waiting downlink datagram if there is one.
  Exchange exchange(const crtp::Packet& up, std::int64_t now_ns) override;
  bool receive(crtp::Packet& out, std::int64_t timeout_ns) override;
  [[nodiscard]] bool needs_polling() const override { return false; }
  [[nodiscard]] int readable_fd() const override { return fd_; }
  [[nodiscard]] const LinkCounters& counters() const override { return counters_; }

 private:
  UdpLink(int fd, bool handshake) : fd_(fd), handshake_(handshake) {}
  // One datagram if any is waiting (or arrives within timeout_ns); malformed ones are counted
  // and skipped.
  bool read_one(crtp::Packet& out, std::int64_t timeout_ns);

  int fd_;
  bool handshake_;
  LinkCounters counters_;
};

// `fbpf radio scan` for UDP: sends the probe 0xFF to each port on `host` and returns the ports
// that answered within `timeout_ms` (cflib: ports 19850-19859, 100 ms).
[[nodiscard]] std::vector<std::uint16_t> scan_udp(const std::string& host, std::uint16_t first_port,
                                                  int count, int timeout_ms);

}  // namespace fbpf::drivers::radio
