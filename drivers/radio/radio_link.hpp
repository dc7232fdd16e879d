// A link to one Crazyflie through a Crazyradio: radio settings from the URI, the safelink
// handshake and sequence bits, link statistics, and reopening the dongle after it was unplugged
// (docs/crtp.md §2 safelink, §4).
// Thread context: thread-bound (the radio thread). exchange() is RT-safe while the dongle is
// present; while it is absent it returns kDisconnected at once, and every reopen_period_ns it
// tries to reopen (which enumerates USB and allocates).
#pragma once

#include <cstdint>
#include <memory>

#include "core/common/expected.hpp"
#include "drivers/radio/crazyradio.hpp"
#include "drivers/radio/link.hpp"
#include "drivers/radio/uri.hpp"

namespace fbpf::drivers::radio {

struct RadioLinkOptions {
  RadioUri uri;
  std::uint8_t power = 3;  // 0 dBm
  std::uint8_t arc = 3;
  std::uint8_t ard = 0xA0;
  UsbTimeouts timeouts;
  std::int64_t reopen_period_ns = 500'000'000;
  int safelink_attempts = 10;  // cflib's
};

class RadioLink final : public Link {
 public:
  // Opens the dongle, configures it and, when the URI asks for it, enables safelink. Fails when
  // no matching dongle is present.
  [[nodiscard]] static Expected<std::unique_ptr<RadioLink>> open(const RadioLinkOptions& options,
                                                                 std::int64_t now_ns);

  Exchange exchange(const crtp::Packet& up, std::int64_t now_ns) override;
  bool receive(crtp::Packet& out, std::int64_t timeout_ns) override;
  [[nodiscard]] bool needs_polling() const override { return true; }
  [[nodiscard]] bool polls_when_idle() const override { return options_.uri.autoping; }
  [[nodiscard]] const LinkCounters& counters() const override { return counters_; }

  [[nodiscard]] const DongleInfo& dongle() const { return dongle_; }
  [[nodiscard]] bool inline_mode() const { return radio_ && radio_->inline_mode(); }

 private:
  RadioLink(const RadioLinkOptions& options, std::unique_ptr<UsbContext> usb);
  // Opens and configures the dongle, then runs the safelink handshake. False when absent.
  bool connect(std::int64_t now_ns);
  void handshake();
  void lost(std::int64_t now_ns);

  RadioLinkOptions options_;
  RadioSettings settings_;
  std::unique_ptr<UsbContext> usb_;
  std::unique_ptr<Crazyradio> radio_;
  DongleInfo dongle_;
  std::int64_t last_open_attempt_ns_ = 0;
  // Safelink: the next uplink's up bit and the down bit of the next downlink we expect.
  bool safelink_ = false;
  std::uint8_t up_bit_ = 0;
  std::uint8_t down_bit_ = 0;
  LinkCounters counters_;
  LinkQualityWindow window_;
};

}  // namespace fbpf::drivers::radio
