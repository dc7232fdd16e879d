// What the daemon's start-up and the bench tools do with a link before or beside the radio
// thread: a request that waits for its reply (resent without safelink, polled on a radio), the
// Crazyflie's identity (link source banner, protocol version, firmware, device type), an echo
// round trip, and the scan for Crazyflies on every Crazyradio's channels (docs/crtp.md).
// Thread context: thread-bound (the link's thread, before the RadioWorker owns the link). These
// block up to their timeouts and may allocate: start-up and tools, never the radio thread.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/common/expected.hpp"
#include "core/proto/crtp/packet.hpp"
#include "drivers/radio/crazyradio.hpp"
#include "drivers/radio/link.hpp"
#include "drivers/radio/uri.hpp"

namespace fbpf::drivers::radio {

// Picks the reply out of the downlink.
using ReplyMatch = std::function<bool(const crtp::Packet&)>;
// Sees every other downlink packet that came while waiting (console text, late replies).
using DownlinkSink = std::function<void(const crtp::Packet&)>;

struct RequestOptions {
  std::int64_t timeout_ns = 1'000'000'000;
  // Without safelink a request may be lost silently: it is resent this often (cflib: 0.2 s).
  // With safelink it is sent again only until one send was delivered.
  std::int64_t resend_period_ns = 200'000'000;
  // After a send that found the dongle gone, wait this long before the next try.
  std::int64_t disconnected_pause_ns = 10'000'000;
  // UDP links wait this long per receive while the reply is not there.
  std::int64_t receive_wait_ns = 10'000'000;
  DownlinkSink on_other;  // may be empty
};

// Sends `request` and waits for a downlink packet that `match` accepts, polling with null
// packets on links that need it. Returns the packet, or nothing after `options.timeout_ns`.
[[nodiscard]] std::optional<crtp::Packet> request_reply(Link& link, const crtp::Packet& request,
                                                        const ReplyMatch& match,
                                                        const RequestOptions& options = {});

// What a Crazyflie says about itself. The firmware and the device type are asked only once the
// protocol version came (a link that does not answer that is not worth waiting on twice more).
struct CrazyflieIdentity {
  bool crazyflie_banner = false;  // 15:1 answered "Bitcraze Crazyflie" (cflib's first question)
  std::optional<int> protocol_version;
  std::optional<std::string> firmware;
  std::optional<std::string> device_type;
};

// The platform version queries (13:1) after the link source (15:1), each with `options`.
[[nodiscard]] CrazyflieIdentity probe_protocol(Link& link, const RequestOptions& options = {});

// One echo (15:0) of a 12-byte payload (crazyswarm's layout: u32 id, u64 microseconds); the
// round trip in nanoseconds, or nothing when no matching echo came within the timeout.
[[nodiscard]] std::optional<std::int64_t> echo_round_trip(Link& link, std::uint32_t id,
                                                          const RequestOptions& options = {});

struct ChannelScanOptions {
  std::vector<Datarate> rates = {Datarate::k2M};
  std::uint64_t address = kDefaultAddress;
  std::uint8_t max_channel = kMaxChannel;  // channels 0..max_channel
};

// The links one dongle reaches: a null packet on every channel at every rate (rates outer,
// channels inner); each one acked is a RadioUri (dongle index, channel, rate, address). A
// failed configure or send is a channel without a Crazyflie.
[[nodiscard]] std::vector<RadioUri> scan_channels(Crazyradio& dongle, int dongle_index,
                                                  const ChannelScanOptions& options);

struct DongleScan {
  DongleInfo info;
  std::string open_error;  // why the dongle could not be opened for the scan, or empty
  std::vector<RadioUri> found;
};

// Every Crazyradio on the bus (1915:7777), each opened in turn and scanned.
[[nodiscard]] Expected<std::vector<DongleScan>> scan_radios(UsbContext& usb,
                                                            const ChannelScanOptions& options);

}  // namespace fbpf::drivers::radio
