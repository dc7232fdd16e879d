#include "drivers/radio/radio_link.hpp"

#include <array>

#include "core/proto/crtp/service.hpp"

namespace fbpf::drivers::radio {

namespace {

constexpr std::uint8_t kUpBit = 0x08;
constexpr std::uint8_t kDownBit = 0x04;

}  // namespace

Expected<std::unique_ptr<RadioLink>> RadioLink::open(const RadioLinkOptions& options,
                                                     std::int64_t now_ns) {
  auto usb = UsbContext::create();
  if (!usb) {
    return Unexpected(usb.error());
  }
  std::unique_ptr<RadioLink> link(new RadioLink(options, std::move(*usb)));
  auto radio = Crazyradio::open(*link->usb_, options.uri, options.timeouts);
  if (!radio) {
    return Unexpected(radio.error());
  }
  link->radio_ = std::move(*radio);
  link->dongle_ = link->radio_->info();
  // Reopen the same dongle after an unplug even when it was chosen by index.
  link->options_.uri.dongle_serial = link->dongle_.serial;
  if (const LinkError e = link->radio_->configure(link->settings_); e != LinkError::kNone) {
    return make_error(std::string("configuring the Crazyradio: ") + to_string(e));
  }
  link->counters_.connected = true;
  link->last_open_attempt_ns_ = now_ns;
  link->handshake();
  return link;
}

RadioLink::RadioLink(const RadioLinkOptions& options, std::unique_ptr<UsbContext> usb)
    : options_(options), usb_(std::move(usb)) {
  settings_.channel = options.uri.channel;
  settings_.datarate = options.uri.datarate;
  settings_.address = options.uri.address;
  settings_.power = options.power;
  settings_.arc = options.arc;
  settings_.ard = options.ard;
  settings_.ack = true;
}

void RadioLink::handshake() {
  safelink_ = false;
  up_bit_ = 0;
  down_bit_ = 0;
  if (!options_.uri.safelink) {
    counters_.safelink = false;
    return;
  }
  const crtp::Packet enable = crtp::encode_safelink_enable();
  std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
  const std::size_t size = enable.write_frame(frame);
  for (int attempt = 0; attempt < options_.safelink_attempts; ++attempt) {
    crtp::Ack ack;
    const LinkError e = radio_->send({frame.data(), size}, ack);
    if (e == LinkError::kDisconnected) {
      return;
    }
    // cflib requires the echo: an old nRF firmware acks without knowing safelink.
    if (e == LinkError::kNone && ack.has_packet && ack.packet == enable) {
      safelink_ = true;
      break;
    }
  }
  counters_.safelink = safelink_;
}

bool RadioLink::connect(std::int64_t now_ns) {
  last_open_attempt_ns_ = now_ns;
  auto radio = Crazyradio::open(*usb_, options_.uri, options_.timeouts);
  if (!radio) {
    return false;
  }
  radio_ = std::move(*radio);
  if (radio_->configure(settings_) != LinkError::kNone) {
    radio_.reset();
    return false;
  }
  ++counters_.reopens;
  counters_.connected = true;
  handshake();
  return radio_ != nullptr;
}

void RadioLink::lost(std::int64_t now_ns) {
  radio_.reset();
  ++counters_.disconnects;
  counters_.connected = false;
  last_open_attempt_ns_ = now_ns;
}

Exchange RadioLink::exchange(const crtp::Packet& up, std::int64_t now_ns) {
  Exchange result;
  if (!radio_ && (now_ns - last_open_attempt_ns_ < options_.reopen_period_ns || !connect(now_ns))) {
    result.error = LinkError::kDisconnected;
    return result;
  }
  crtp::Packet framed = up;
  if (safelink_) {
    framed.header =
        static_cast<std::uint8_t>((up.header & ~(kUpBit | kDownBit)) | (up_bit_ != 0 ? kUpBit : 0) |
                                  (down_bit_ != 0 ? kDownBit : 0));
  }
  std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
  const std::size_t size = framed.write_frame(frame);
  crtp::Ack ack;
  result.error = radio_->send({frame.data(), size}, ack);
  result.status = ack.status;
  ++counters_.sent;
  switch (result.error) {
    case LinkError::kNone:
      ++counters_.acked;
      counters_.consecutive_failures = 0;
      break;
    case LinkError::kNoAck:
      ++counters_.no_ack;
      break;
    case LinkError::kTimeout:
      ++counters_.timeouts;
      break;
    case LinkError::kBadResponse:
      ++counters_.bad_responses;
      break;
    case LinkError::kDisconnected:
      lost(now_ns);
      break;
    case LinkError::kIo:
      ++counters_.io_errors;
      break;
  }
  if (result.error != LinkError::kNone) {
    ++counters_.consecutive_failures;
  }
  window_.add(result.error == LinkError::kNone, ack.status.retries);
  window_.update(counters_);
  if (result.error != LinkError::kNone) {
    return result;
  }
  bool accept = ack.has_packet;
  if (safelink_) {
    up_bit_ ^= 1U;
    if (ack.has_packet) {
      if (((ack.packet.header & kDownBit) != 0) == (down_bit_ != 0)) {
        down_bit_ ^= 1U;
      } else {
        accept = false;  // a repeat of the previous downlink packet
        ++counters_.safelink_dropped;
      }
    }
  }
  if (accept && !crtp::is_empty_downlink(ack)) {
    result.has_downlink = true;
    result.downlink = ack.packet;
    ++counters_.downlink_packets;
  }
  return result;
}

bool RadioLink::receive(crtp::Packet& /*out*/, std::int64_t /*timeout_ns*/) {
  return false;
}

}  // namespace fbpf::drivers::radio
