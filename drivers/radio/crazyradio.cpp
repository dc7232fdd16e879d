#include "drivers/radio/crazyradio.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstring>
#include <string_view>

#include <libusb-1.0/libusb.h>

namespace fbpf::drivers::radio {

namespace {

constexpr std::uint8_t kRequestTypeVendorOut = 0x40;
constexpr unsigned char kEndpointOut = 0x01;
constexpr unsigned char kEndpointIn = 0x81;
constexpr int kInterface = 0;
constexpr int kConfiguration = 1;
// A bulk IN asks for a whole endpoint packet: the dongle sends at most 33 bytes (legacy) or
// 34 (inline with RSSI).
constexpr int kInBufferBytes = 64;
constexpr std::size_t kInlineHeaderBytes = 8;
constexpr unsigned kInlineAckEnableBit = 0x10;
constexpr std::uint16_t kInlineModeOn = 1;
constexpr unsigned kDrainTimeoutMs = 1;
// cflib refuses dongles below 0.3.
constexpr std::uint16_t kMinimumBcd = 0x0030;

int from_bcd(std::uint8_t byte) {
  return (byte >> 4) * 10 + (byte & 0x0F);
}

LinkError from_libusb(int code) {
  switch (code) {
    case LIBUSB_SUCCESS:
      return LinkError::kNone;
    case LIBUSB_ERROR_TIMEOUT:
      return LinkError::kTimeout;
    case LIBUSB_ERROR_NO_DEVICE:
    case LIBUSB_ERROR_NOT_FOUND:
      return LinkError::kDisconnected;
    default:
      return LinkError::kIo;
  }
}

struct DeviceList {
  libusb_device** devices = nullptr;
  ssize_t count = 0;
  ~DeviceList() {
    if (devices != nullptr) {
      libusb_free_device_list(devices, 1);
    }
  }
};

struct Candidate {
  libusb_device* device;
  libusb_device_descriptor descriptor;
};

// The Crazyradios on the bus, ordered by bus and address so that indices are stable.
std::vector<Candidate> crazyradios(const DeviceList& list) {
  std::vector<Candidate> found;
  for (ssize_t i = 0; i < list.count; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list.devices[i], &d) == 0 &&
        d.idVendor == kCrazyradioVendorId && d.idProduct == kCrazyradioProductId) {
      found.push_back({list.devices[i], d});
    }
  }
  std::sort(found.begin(), found.end(), [](const Candidate& a, const Candidate& b) {
    const auto key = [](const Candidate& c) {
      return std::pair(libusb_get_bus_number(c.device), libusb_get_device_address(c.device));
    };
    return key(a) < key(b);
  });
  return found;
}

std::string read_serial(libusb_device_handle* handle, const libusb_device_descriptor& d) {
  if (d.iSerialNumber == 0) {
    return {};
  }
  std::array<unsigned char, 128> text{};
  const int n = libusb_get_string_descriptor_ascii(handle, d.iSerialNumber, text.data(),
                                                   static_cast<int>(text.size()));
  return n > 0
             ? std::string(reinterpret_cast<const char*>(text.data()), static_cast<std::size_t>(n))
             : std::string();
}

DongleInfo describe(const Candidate& c, int index, libusb_device_handle* handle) {
  DongleInfo info;
  info.index = index;
  info.bcd_device = c.descriptor.bcdDevice;
  info.version = version_from_bcd(c.descriptor.bcdDevice);
  info.bus = libusb_get_bus_number(c.device);
  info.address = libusb_get_device_address(c.device);
  if (handle != nullptr) {
    info.serial = read_serial(handle, c.descriptor);
  }
  return info;
}

}  // namespace

DongleVersion version_from_bcd(std::uint16_t bcd_device) {
  DongleVersion v;
  v.major = from_bcd(static_cast<std::uint8_t>(bcd_device >> 8));
  v.minor = from_bcd(static_cast<std::uint8_t>(bcd_device & 0xFF));
  if (v.major == 0 || v.major == 99) {
    v.kind = DongleKind::kPa;
  } else if (v.major == 3 || v.major >= 5) {
    v.kind = DongleKind::kRadio2;
  }
  v.inline_mode = v.kind == DongleKind::kRadio2 && (v.major > 5 || (v.major == 5 && v.minor >= 1));
  v.supported = bcd_device >= kMinimumBcd;
  return v;
}

const char* to_string(DongleKind kind) {
  switch (kind) {
    case DongleKind::kPa:
      return "Crazyradio PA";
    case DongleKind::kRadio2:
      return "Crazyradio 2.0";
    case DongleKind::kUnknown:
      return "Crazyradio (unknown model)";
  }
  return "?";
}

Expected<std::unique_ptr<UsbContext>> UsbContext::create() {
  libusb_context* context = nullptr;
  if (const int rc = libusb_init(&context); rc != 0) {
    return make_error(std::string("libusb_init: ") + libusb_error_name(rc));
  }
  return std::unique_ptr<UsbContext>(new UsbContext(context));
}

UsbContext::~UsbContext() {
  libusb_exit(context_);
}

Expected<std::vector<DongleInfo>> Crazyradio::list(UsbContext& usb) {
  DeviceList list;
  list.count = libusb_get_device_list(usb.get(), &list.devices);
  if (list.count < 0) {
    return make_error(std::string("libusb_get_device_list: ") +
                      libusb_error_name(static_cast<int>(list.count)));
  }
  std::vector<DongleInfo> out;
  int index = 0;
  for (const Candidate& c : crazyradios(list)) {
    libusb_device_handle* handle = nullptr;
    const int rc = libusb_open(c.device, &handle);
    DongleInfo info = describe(c, index++, rc == 0 ? handle : nullptr);
    if (rc != 0) {
      info.open_error = libusb_error_name(rc);
    } else {
      libusb_close(handle);
    }
    out.push_back(std::move(info));
  }
  return out;
}

namespace {
// USB serials are hex digits; cflib upper-cases the one in a URI before comparing.
bool same_serial(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::toupper(static_cast<unsigned char>(x)) ==
                  std::toupper(static_cast<unsigned char>(y));
         });
}
}  // namespace

Expected<std::unique_ptr<Crazyradio>> Crazyradio::open(UsbContext& usb, const RadioUri& uri,
                                                       UsbTimeouts timeouts) {
  DeviceList list;
  list.count = libusb_get_device_list(usb.get(), &list.devices);
  if (list.count < 0) {
    return make_error(std::string("libusb_get_device_list: ") +
                      libusb_error_name(static_cast<int>(list.count)));
  }
  const auto found = crazyradios(list);
  std::string last_error = "no Crazyradio (1915:7777) found";
  for (std::size_t i = 0; i < found.size(); ++i) {
    const bool by_index = uri.dongle_serial.empty();
    if (by_index && uri.dongle_index != kAnyDongle && static_cast<int>(i) != uri.dongle_index) {
      continue;
    }
    libusb_device_handle* handle = nullptr;
    if (const int rc = libusb_open(found[i].device, &handle); rc != 0) {
      last_error =
          std::string("cannot open Crazyradio: ") + libusb_error_name(rc) +
          (rc == LIBUSB_ERROR_ACCESS ? " (install systemd/70-fbpf.rules; README, \"Device access\")"
                                     : "");
      continue;
    }
    DongleInfo info = describe(found[i], static_cast<int>(i), handle);
    if (!by_index && !same_serial(info.serial, uri.dongle_serial)) {
      libusb_close(handle);
      continue;
    }
    if (!info.version.supported) {
      libusb_close(handle);
      return make_error("Crazyradio firmware too old (bcdDevice " +
                        std::to_string(info.bcd_device) + "): update it");
    }
    int configuration = 0;
    if (libusb_get_configuration(handle, &configuration) == 0 && configuration != kConfiguration) {
      libusb_set_configuration(handle, kConfiguration);
    }
    if (const int rc = libusb_claim_interface(handle, kInterface); rc != 0) {
      libusb_close(handle);
      return make_error(std::string("cannot claim the Crazyradio's interface: ") +
                        libusb_error_name(rc));
    }
    return std::unique_ptr<Crazyradio>(new Crazyradio(handle, std::move(info), timeouts));
  }
  if (!uri.dongle_serial.empty()) {
    return make_error("no Crazyradio with serial " + uri.dongle_serial + " (" + last_error + ")");
  }
  if (uri.dongle_index == kAnyDongle && !found.empty()) {
    return make_error("no free Crazyradio among the " + std::to_string(found.size()) + " found (" +
                      last_error + ")");
  }
  if (found.empty()) {
    return make_error("no Crazyradio (1915:7777) found");  // whichever dongle the URI named
  }
  if (uri.dongle_index >= static_cast<int>(found.size())) {
    return make_error("no Crazyradio number " + std::to_string(uri.dongle_index) + " (" +
                      std::to_string(found.size()) + " found)");
  }
  return make_error(last_error);
}

Crazyradio::Crazyradio(libusb_device_handle* handle, DongleInfo info, UsbTimeouts timeouts)
    : handle_(handle),
      info_(std::move(info)),
      timeouts_(timeouts),
      inline_mode_(info_.version.inline_mode) {}

Crazyradio::~Crazyradio() {
  libusb_release_interface(handle_, kInterface);
  libusb_close(handle_);
}

LinkError Crazyradio::control(RadioRequest request, std::uint16_t value,
                              std::span<const std::uint8_t> data) {
  // libusb takes a non-const buffer for both directions; an OUT transfer only reads it.
  std::array<unsigned char, kMaxControlBytes> buffer{};
  if (data.size() > buffer.size()) {
    return LinkError::kIo;  // wLength must never exceed the buffer libusb reads from
  }
  std::copy(data.begin(), data.end(), buffer.begin());
  const int rc = libusb_control_transfer(
      handle_, kRequestTypeVendorOut, static_cast<std::uint8_t>(request), value, 0, buffer.data(),
      static_cast<std::uint16_t>(data.size()), timeouts_.control_ms);
  return rc < 0 ? from_libusb(rc) : LinkError::kNone;
}

LinkError Crazyradio::configure(const RadioSettings& s) {
  LinkError error = LinkError::kNone;
  // Sends one request if `cached` differs from `wanted`, and remembers it once sent.
  const auto apply = [&](auto& cached, auto wanted, RadioRequest request, std::uint16_t value,
                         std::span<const std::uint8_t> data = {}) {
    if (error != LinkError::kNone || (cached && *cached == wanted)) {
      return;
    }
    error = control(request, value, data);
    if (error == LinkError::kNone) {
      cached = wanted;
    }
  };
  if (!inline_mode_) {
    apply(datarate_, s.datarate, RadioRequest::kSetDatarate, static_cast<std::uint8_t>(s.datarate));
    apply(channel_, s.channel, RadioRequest::kSetChannel, s.channel);
  }
  if (!carrier_off_sent_ && error == LinkError::kNone) {
    error = control(RadioRequest::kSetContCarrier, 0);
    carrier_off_sent_ = error == LinkError::kNone;
  }
  if (!inline_mode_) {
    std::array<std::uint8_t, 5> bytes{};
    for (std::size_t i = 0; i < bytes.size(); ++i) {  // most significant byte first
      bytes[i] = static_cast<std::uint8_t>(s.address >> (8 * (4 - i)));
    }
    apply(address_, s.address, RadioRequest::kSetAddress, 0, bytes);
  }
  apply(power_, s.power, RadioRequest::kSetPower, s.power);
  apply(arc_, s.arc, RadioRequest::kSetArc, s.arc);
  apply(ard_, s.ard, RadioRequest::kSetArd, s.ard);
  if (!inline_mode_) {
    apply(ack_, s.ack, RadioRequest::kAckEnable, s.ack ? 1 : 0);
  } else {
    apply(inline_on_, true, RadioRequest::kSetInlineMode, kInlineModeOn);
    if (error == LinkError::kIo) {
      // The dongle stalled the request: no inline mode after all; configure the legacy way.
      inline_mode_ = false;
      error = LinkError::kNone;
      return configure(s);
    }
    inline_settings_ = s;
  }
  return error;
}

LinkError Crazyradio::drain() {
  std::array<unsigned char, kInBufferBytes> in{};
  int received = 0;
  const int rc = libusb_bulk_transfer(handle_, kEndpointIn, in.data(), kInBufferBytes, &received,
                                      kDrainTimeoutMs);
  if (rc == LIBUSB_SUCCESS || rc == LIBUSB_ERROR_TIMEOUT) {
    drain_before_send_ = false;
    return LinkError::kNone;
  }
  return from_libusb(rc);
}

LinkError Crazyradio::send(std::span<const std::uint8_t> frame, crtp::Ack& ack) {
  ack = crtp::Ack{};
  if (frame.empty() || frame.size() > crtp::kMaxAckPayloadBytes) {
    return LinkError::kIo;
  }
  if (drain_before_send_) {
    if (const LinkError e = drain(); e != LinkError::kNone) {
      return e;
    }
  }
  std::array<unsigned char, kInlineHeaderBytes + crtp::kMaxAckPayloadBytes> out{};
  std::size_t out_size = 0;
  if (inline_mode_) {
    const RadioSettings& s = inline_settings_;
    out[0] = static_cast<unsigned char>(kInlineHeaderBytes + frame.size());
    out[1] = static_cast<unsigned char>(static_cast<unsigned>(s.datarate) |
                                        (s.ack ? kInlineAckEnableBit : 0U));
    out[2] = s.channel;
    for (std::size_t i = 0; i < 5; ++i) {
      out[3 + i] = static_cast<unsigned char>(s.address >> (8 * (4 - i)));
    }
    out_size = kInlineHeaderBytes;
  }
  std::memcpy(out.data() + out_size, frame.data(), frame.size());
  out_size += frame.size();
  int transferred = 0;
  int rc = libusb_bulk_transfer(handle_, kEndpointOut, out.data(), static_cast<int>(out_size),
                                &transferred, timeouts_.out_ms);
  if (rc != LIBUSB_SUCCESS) {
    return from_libusb(rc);
  }
  const bool acking = inline_mode_ ? true : ack_.value_or(true);
  if (!acking) {
    return LinkError::kNone;  // no IN transfer in legacy no-ack mode
  }
  std::array<unsigned char, kInBufferBytes> in{};
  int received = 0;
  rc = libusb_bulk_transfer(handle_, kEndpointIn, in.data(), kInBufferBytes, &received,
                            timeouts_.in_ms);
  if (rc != LIBUSB_SUCCESS) {
    if (rc == LIBUSB_ERROR_TIMEOUT) {
      drain_before_send_ = true;
    }
    return from_libusb(rc);
  }
  const std::span<const std::uint8_t> bytes(in.data(), static_cast<std::size_t>(received));
  auto decoded =
      inline_mode_ ? crtp::decode_inline_ack(bytes, false) : crtp::decode_legacy_ack(bytes);
  if (!decoded) {
    return LinkError::kBadResponse;
  }
  ack = *decoded;
  return ack.status.acked ? LinkError::kNone : LinkError::kNoAck;
}

}  // namespace fbpf::drivers::radio
