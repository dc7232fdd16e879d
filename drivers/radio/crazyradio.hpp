// The Crazyradio PA / 2.0 dongle through libusb (docs/crtp.md §1): finding it by
// 1915:7777, telling PA from 2.0 and the firmware version by bcdDevice, the vendor setup
// requests (cached: a request goes out only when its value changes) and one packet = bulk OUT
// then bulk IN with the status byte. A Crazyradio 2.0 with firmware >= 5.1 runs in inline mode,
// where channel, rate, address and ack travel in each OUT transfer instead of setup requests.
// libusb types stay in this driver's .cpp files.
// Thread context: thread-bound (the radio thread, or a tool's main thread). send() and a
// configure() that changes nothing do not allocate; open/list do.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/common/expected.hpp"
#include "core/proto/crtp/downlink.hpp"
#include "core/proto/crtp/packet.hpp"
#include "drivers/radio/link.hpp"
#include "drivers/radio/uri.hpp"

struct libusb_context;
struct libusb_device_handle;

namespace fbpf::drivers::radio {

inline constexpr std::uint16_t kCrazyradioVendorId = 0x1915;
inline constexpr std::uint16_t kCrazyradioProductId = 0x7777;

// Vendor requests (bmRequestType 0x40).
enum class RadioRequest : std::uint8_t {
  kSetChannel = 0x01,
  kSetAddress = 0x02,
  kSetDatarate = 0x03,
  kSetPower = 0x04,
  kSetArd = 0x05,
  kSetArc = 0x06,
  kAckEnable = 0x10,
  kSetContCarrier = 0x20,
  kSetInlineMode = 0x23,
};

enum class DongleKind : std::uint8_t { kPa, kRadio2, kUnknown };

// What bcdDevice says (two BCD bytes, major.minor). PA: 0.52, 0.53 and the dev build "99.55".
// Crazyradio 2.0: 3.2 on firmware 1.x, the real version from 5.0.
struct DongleVersion {
  DongleKind kind = DongleKind::kUnknown;
  int major = 0;
  int minor = 0;
  bool inline_mode = false;  // Crazyradio 2.0 firmware >= 5.1
  bool supported = false;    // cflib refuses below 0.3
};
[[nodiscard]] DongleVersion version_from_bcd(std::uint16_t bcd_device);
[[nodiscard]] const char* to_string(DongleKind kind);

struct DongleInfo {
  int index = 0;  // among the Crazyradios found, ordered by bus and address
  std::string serial;
  std::uint16_t bcd_device = 0;
  DongleVersion version;
  int bus = 0;
  int address = 0;
  std::string open_error;  // why the serial could not be read (e.g. permissions), or empty
};

// The radio settings a link wants. Power: 0 = -18, 1 = -12, 2 = -6, 3 = 0 dBm. ARD: the raw
// request value (0x80 | n = wait for an n-byte ack payload; default 0xA0, 32 bytes).
struct RadioSettings {
  std::uint8_t channel = 2;
  Datarate datarate = Datarate::k2M;
  std::uint64_t address = kDefaultAddress;
  std::uint8_t power = 3;
  std::uint8_t arc = 3;
  std::uint8_t ard = 0xA0;
  bool ack = true;
};

// The link-cpp timeouts.
struct UsbTimeouts {
  unsigned control_ms = 1000;
  unsigned out_ms = 100;
  unsigned in_ms = 10;
};

// Owns a libusb context. libusb's own hotplug monitor keeps its device list current.
class UsbContext {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<UsbContext>> create();
  ~UsbContext();
  UsbContext(const UsbContext&) = delete;
  UsbContext& operator=(const UsbContext&) = delete;
  [[nodiscard]] libusb_context* get() const { return context_; }

 private:
  explicit UsbContext(libusb_context* context) : context_(context) {}
  libusb_context* context_;
};

class Crazyradio {
 public:
  // Every Crazyradio found (1915:7777), with serial and version.
  [[nodiscard]] static Expected<std::vector<DongleInfo>> list(UsbContext& usb);
  // The dongle `uri` selects (by serial, or by index when the serial is empty).
  [[nodiscard]] static Expected<std::unique_ptr<Crazyradio>> open(UsbContext& usb,
                                                                  const RadioUri& uri,
                                                                  UsbTimeouts timeouts = {});
  ~Crazyradio();
  Crazyradio(const Crazyradio&) = delete;
  Crazyradio& operator=(const Crazyradio&) = delete;

  [[nodiscard]] const DongleInfo& info() const { return info_; }
  [[nodiscard]] bool inline_mode() const { return inline_mode_; }

  // Brings the dongle to `settings`, sending only the requests whose value differs from what
  // was last sent (everything after open). Order after open, legacy: data rate, channel,
  // continuous carrier off, address, power, ARC, ARD, ack; inline: carrier off, power, ARC, ARD,
  // inline mode on (a later channel/address/rate/ack request would turn inline mode off).
  LinkError configure(const RadioSettings& settings);

  // Sends one frame (CRTP header + data) and reads the ack. With ack disabled in legacy mode
  // there is no IN transfer and `ack` says not acked.
  LinkError send(std::span<const std::uint8_t> frame, crtp::Ack& ack);

 private:
  Crazyradio(libusb_device_handle* handle, DongleInfo info, UsbTimeouts timeouts);
  // A vendor OUT request with up to kMaxControlBytes of data (the address takes 5); more is
  // refused (kIo) without a transfer.
  static constexpr std::size_t kMaxControlBytes = 8;
  LinkError control(RadioRequest request, std::uint16_t value,
                    std::span<const std::uint8_t> data = {});
  LinkError drain();

  libusb_device_handle* handle_;
  DongleInfo info_;
  UsbTimeouts timeouts_;
  bool inline_mode_ = false;
  bool drain_before_send_ = false;  // a late ack may still sit in the IN endpoint
  // The values last sent to the dongle; empty = unknown.
  std::optional<std::uint8_t> channel_;
  std::optional<Datarate> datarate_;
  std::optional<std::uint64_t> address_;
  std::optional<std::uint8_t> power_;
  std::optional<std::uint8_t> arc_;
  std::optional<std::uint8_t> ard_;
  std::optional<bool> ack_;
  std::optional<bool> inline_on_;
  bool carrier_off_sent_ = false;
  // Inline mode carries these with each packet.
  RadioSettings inline_settings_;
};

}  // namespace fbpf::drivers::radio
