#include "drivers/radio/link_tools.hpp"

#include <algorithm>
#include <array>
#include <cstring>

#include "core/common/units.hpp"
#include "core/proto/crtp/downlink.hpp"
#include "core/proto/crtp/service.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/radio_worker.hpp"

namespace fbpf::drivers::radio {

namespace {

using core::kNsPerUs;
using platform::now_ns;

void pause_ns(std::int64_t ns) {
  platform::sleep_for_ns(ns);
}

}  // namespace

std::optional<crtp::Packet> request_reply(Link& link, const crtp::Packet& request,
                                          const ReplyMatch& match, const RequestOptions& options) {
  const std::int64_t start_ns = now_ns();
  std::int64_t sent_ns = 0;
  bool delivered = false;
  const bool safelink = link.counters().safelink;
  for (std::int64_t now = start_ns; now - start_ns < options.timeout_ns; now = now_ns()) {
    Exchange e;
    crtp::Packet down;
    bool got = false;
    if (!delivered || (!safelink && now - sent_ns >= options.resend_period_ns)) {
      e = link.exchange(request, now);
      delivered = e.error == LinkError::kNone;
      sent_ns = now;
      got = e.has_downlink;
      down = e.downlink;
    } else if (link.needs_polling()) {
      e = link.exchange(crtp::null_packet(), now);
      got = e.has_downlink;
      down = e.downlink;
    } else {
      got = link.receive(down, options.receive_wait_ns);
    }
    if (e.error == LinkError::kDisconnected) {
      pause_ns(options.disconnected_pause_ns);
    }
    if (got && match(down)) {
      return down;
    }
    if (got && options.on_other) {
      options.on_other(down);
    }
  }
  return std::nullopt;
}

namespace {

// One platform version query (13:1): the decoded answer as a Value, or nothing.
template <class Value, class Decoded>
std::optional<Value> version_query(Link& link, crtp::VersionCommand command,
                                   Decoded (*decode)(const crtp::Packet&),
                                   const RequestOptions& options) {
  const auto reply = request_reply(
      link, crtp::encode_version_request(command),
      [decode](const crtp::Packet& p) { return static_cast<bool>(decode(p)); }, options);
  if (!reply) {
    return std::nullopt;
  }
  return Value(*decode(*reply));
}

}  // namespace

CrazyflieIdentity probe_protocol(Link& link, const RequestOptions& options) {
  CrazyflieIdentity id;
  // cflib asks for the link source first and only trusts a Crazyflie banner.
  id.crazyflie_banner =
      request_reply(link, crtp::encode_link_source(), crtp::is_crazyflie_source_reply, options)
          .has_value();
  id.protocol_version = version_query<int>(link, crtp::VersionCommand::kProtocol,
                                           &crtp::decode_protocol_version, options);
  if (!id.protocol_version) {
    return id;
  }
  id.firmware = version_query<std::string>(link, crtp::VersionCommand::kFirmware,
                                           &crtp::decode_firmware_version, options);
  id.device_type = version_query<std::string>(link, crtp::VersionCommand::kDeviceType,
                                              &crtp::decode_device_type, options);
  return id;
}

std::optional<std::int64_t> echo_round_trip(Link& link, std::uint32_t id,
                                            const RequestOptions& options) {
  std::array<std::uint8_t, 12> payload{};
  const std::int64_t start_ns = now_ns();
  const auto start_us = static_cast<std::uint64_t>(start_ns / kNsPerUs);
  std::memcpy(payload.data(), &id, sizeof id);
  std::memcpy(payload.data() + sizeof id, &start_us, sizeof start_us);
  const auto reply = request_reply(
      link, crtp::encode_echo(payload),
      [&](const crtp::Packet& p) {
        const auto echoed = crtp::decode_echo(p);
        return echoed && echoed->size() == payload.size() &&
               std::equal(echoed->begin(), echoed->end(), payload.begin());
      },
      options);
  if (!reply) {
    return std::nullopt;
  }
  return now_ns() - start_ns;
}

std::vector<RadioUri> scan_channels(Crazyradio& dongle, int dongle_index,
                                    const ChannelScanOptions& options) {
  std::vector<RadioUri> found;
  RadioSettings s;
  s.address = options.address;
  const crtp::Packet null = crtp::null_packet();
  std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
  const std::size_t size = null.write_frame(frame);
  for (Datarate rate : options.rates) {
    s.datarate = rate;
    for (int ch = 0; ch <= options.max_channel; ++ch) {
      s.channel = static_cast<std::uint8_t>(ch);
      crtp::Ack ack;
      if (dongle.configure(s) == LinkError::kNone &&
          dongle.send({frame.data(), size}, ack) == LinkError::kNone) {
        RadioUri uri;
        uri.dongle_index = dongle_index;
        uri.channel = s.channel;
        uri.datarate = rate;
        uri.address = options.address;
        found.push_back(uri);
      }
    }
  }
  return found;
}

Expected<std::vector<DongleScan>> scan_radios(UsbContext& usb, const ChannelScanOptions& options) {
  auto dongles = Crazyradio::list(usb);
  if (!dongles) {
    return Unexpected(dongles.error());
  }
  std::vector<DongleScan> out;
  for (const DongleInfo& d : *dongles) {
    DongleScan scan;
    scan.info = d;
    RadioUri select;
    select.dongle_index = d.index;
    auto dongle = Crazyradio::open(usb, select);
    if (!dongle) {
      scan.open_error = dongle.error().message;
    } else {
      scan.found = scan_channels(**dongle, d.index, options);
    }
    out.push_back(std::move(scan));
  }
  return out;
}

}  // namespace fbpf::drivers::radio
