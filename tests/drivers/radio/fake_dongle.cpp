#include "tests/drivers/radio/fake_dongle.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>
#include <string_view>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "core/common/units.hpp"

namespace fbpf::tests {

namespace {

std::int64_t monotonic_ns() {
  using core::kNsPerS;
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return std::int64_t{t.tv_sec} * kNsPerS + t.tv_nsec;
}

std::vector<std::uint8_t> string_descriptor(std::string_view text) {
  std::vector<std::uint8_t> out{static_cast<std::uint8_t>(2 + 2 * text.size()), 0x03};
  for (char c : text) {
    out.push_back(static_cast<std::uint8_t>(c));
    out.push_back(0);
  }
  return out;
}

int connected_udp_socket(std::uint16_t port) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  sockaddr_in peer{};
  peer.sin_family = AF_INET;
  peer.sin_port = htons(port);
  peer.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || connect(fd, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0) {
    const std::string reason = std::strerror(errno);
    if (fd >= 0) {
      close(fd);
    }
    throw std::runtime_error("fake Crazyradio bridge to udp://127.0.0.1:" + std::to_string(port) +
                             ": " + reason);
  }
  return fd;
}

}  // namespace

std::vector<std::uint8_t> crazyradio_descriptors(std::uint16_t bcd) {
  return {0x12,
          0x01,
          0x00,
          0x02,
          0x00,
          0x00,
          0x00,
          0x40,
          0x15,
          0x19,
          0x77,
          0x77,
          static_cast<std::uint8_t>(bcd & 0xFF),
          static_cast<std::uint8_t>(bcd >> 8),
          0x01,
          0x02,
          0x03,
          0x01,
          0x09,
          0x02,
          0x20,
          0x00,
          0x01,
          0x01,
          0x00,
          0x80,
          0x32,
          0x09,
          0x04,
          0x00,
          0x00,
          0x02,
          0xFF,
          0x00,
          0x00,
          0x00,
          0x07,
          0x05,
          0x81,
          0x02,
          0x40,
          0x00,
          0x00,
          0x07,
          0x05,
          0x01,
          0x02,
          0x40,
          0x00,
          0x00};
}

FakeVehicle::FakeVehicle(const FakeVehicleOptions& vehicle, std::uint16_t bridge_udp_port)
    : options(vehicle) {
  if (bridge_udp_port != 0) {
    peer_fd_ = connected_udp_socket(bridge_udp_port);
  }
}

FakeVehicle::~FakeVehicle() {
  if (peer_fd_ >= 0) {
    close(peer_fd_);
  }
}

void FakeVehicle::reply(std::uint8_t header, const std::vector<std::uint8_t>& data) {
  crtp::Packet p;
  p.header = header;
  p.size = static_cast<std::uint8_t>(std::min(data.size(), crtp::kMaxDataBytes));
  std::memcpy(p.data.data(), data.data(), p.size);
  queue_.push_back(p);
}

void FakeVehicle::deliver(const crtp::Packet& p) {
  if (p.is_null()) {
    return;  // a poll: it only pulls the downlink
  }
  accepted_.push_back(p);
  if (peer_fd_ < 0) {
    answer(p);
    return;
  }
  crtp::Packet forwarded = p;
  if (safelink_) {
    // The sequence bits are the nRF51's business: the STM32 side never sees them.
    forwarded.header = static_cast<std::uint8_t>(p.header & ~(kUpBit | kDownBit));
  }
  std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
  const std::size_t size = forwarded.write_frame(frame);
  // A peer not listening (yet) loses the packet, as a radio packet to a Crazyflie that is off.
  static_cast<void>(send(peer_fd_, frame.data(), size, MSG_DONTWAIT | MSG_NOSIGNAL));
}

void FakeVehicle::answer(const crtp::Packet& p) {
  if (p.is(crtp::Port::kLink, 0)) {
    queue_.push_back(p);  // echo
  } else if (p.is(crtp::Port::kLink, 1)) {
    std::vector<std::uint8_t> banner(30, 0);
    std::memcpy(banner.data(), "Bitcraze Crazyflie", 18);
    reply(0xFD, banner);
  } else if (p.is(crtp::Port::kPlatform, 1) && p.size >= 1 && p.data[0] == 0x00) {
    const auto v = static_cast<std::uint32_t>(options.protocol_version);
    reply(0xDD, {0x00, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                 static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
  } else if (p.is(crtp::Port::kPlatform, 1) && p.size >= 1 && p.data[0] == 0x01) {
    std::vector<std::uint8_t> text(1 + options.firmware.size(), 0x01);
    std::copy(options.firmware.begin(), options.firmware.end(), text.begin() + 1);
    reply(0xDD, text);
  } else if (p.is(crtp::Port::kSupervisor, 1) && p.size >= 2 && p.data[0] == 0x01) {
    reply(0x9D, {0x81, 0x01, p.data[1]});
  }
}

void FakeVehicle::pull_from_peer() {
  while (peer_fd_ >= 0 && queue_.size() < kBridgeQueuePackets) {
    std::array<std::uint8_t, crtp::kMaxFrameBytes + 1> datagram{};
    const ssize_t n = recv(peer_fd_, datagram.data(), datagram.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        return;
      }
      continue;  // an ICMP error (peer not listening) reported on the socket: read on
    }
    // An empty or oversize datagram fits no ack: dropped.
    if (auto p = crtp::packet_from_frame(
            {datagram.data(), std::min(static_cast<std::size_t>(n), datagram.size())})) {
      queue_.push_back(*p);
    }
  }
}

std::vector<std::uint8_t> FakeVehicle::receive(const std::vector<std::uint8_t>& frame) {
  crtp::Packet p = *crtp::packet_from_frame(frame);
  if (p.is_null() && p.size >= 2 && p.data[0] == 0x05) {  // safelink on/off (nRF51 side)
    safelink_ = p.data[1] == 1;
    last_up_ = 1;
    down_ = 1;
    return frame;  // echoed in the ack
  }
  pull_from_peer();
  // The ack payload is loaded before the packet arrives (ESB): a reply to this packet comes
  // in a later ack, as from a real Crazyflie.
  if (!safelink_) {
    auto ack = next_downlink(false);
    deliver(p);
    return ack;
  }
  const std::uint8_t host_down = (p.header & kDownBit) != 0 ? 1 : 0;
  if (host_down != down_) {
    down_ = host_down;
    last_downlink_ = next_downlink(true);
  }
  const std::uint8_t up = (p.header & kUpBit) != 0 ? 1 : 0;
  if (up != last_up_) {
    last_up_ = up;
    deliver(p);
  }
  return last_downlink_;
}

std::vector<std::uint8_t> FakeVehicle::next_downlink(bool with_down_bit) {
  std::vector<std::uint8_t> out;
  if (queue_.empty()) {
    out.push_back(0xF3);
  } else {
    const crtp::Packet p = queue_.front();
    queue_.pop_front();
    out.resize(p.frame_size());
    p.write_frame(out);
  }
  if (with_down_bit) {
    out[0] = static_cast<std::uint8_t>((out[0] & ~kDownBit) | (down_ != 0 ? kDownBit : 0));
  }
  return out;
}

std::optional<std::vector<std::uint8_t>> FakeDongle::radio_packet(const std::uint8_t* bytes,
                                                                  std::size_t size) {
  const std::int64_t t_ns = monotonic_ns();
  ++bulk_outs;
  std::vector<std::uint8_t> frame(bytes, bytes + size);
  if (radio.inline_mode) {
    if (size < kInlineHeaderBytes) {
      return std::nullopt;
    }
    radio.datarate = bytes[1] & 0x03;
    radio.ack_enabled = (bytes[1] & 0x10) != 0;
    radio.channel = bytes[2];
    radio.address = 0;
    for (std::size_t i = 0; i < 5; ++i) {
      radio.address = (radio.address << 8) | bytes[3 + i];
    }
    frame.assign(bytes + kInlineHeaderBytes, bytes + std::min<std::size_t>(size, bytes[0]));
  }
  const bool heard = !frame.empty() && frame.size() <= crtp::kMaxFrameBytes &&
                     !radio.cont_carrier && radio.channel == vehicle.options.channel &&
                     radio.datarate == vehicle.options.datarate &&
                     radio.address == vehicle.options.address;
  std::vector<std::uint8_t> payload;
  bool acked = false;
  if (heard) {
    air.push_back({t_ns, frame});
    payload = vehicle.receive(frame);
    acked = radio.ack_enabled;
    if (drop_acks > 0) {
      --drop_acks;
      acked = false;
    }
  }
  const auto status = static_cast<std::uint8_t>(
      acked ? (0x01 | 0x02 | (vehicle.options.retries & 0x0F) << 4) : 0x00);
  std::vector<std::uint8_t> answer;
  if (radio.inline_mode) {
    answer = {0, status};
    if (acked) {
      answer.insert(answer.end(), payload.begin(), payload.end());
    }
    answer[0] = static_cast<std::uint8_t>(answer.size());
  } else if (radio.ack_enabled) {
    answer = {status};
    if (acked) {
      answer.insert(answer.end(), payload.begin(), payload.end());
    }
  } else {
    return std::nullopt;
  }
  if (stall_in > 0) {
    --stall_in;
    return std::nullopt;
  }
  if (!forced_answers.empty()) {
    answer = std::move(forced_answers.front());
    forced_answers.pop_front();
  }
  return answer;
}

int FakeDongle::control(std::uint8_t* buffer, int& actual) {
  struct {
    std::uint8_t bRequestType, bRequest;
    std::uint16_t wValue, wIndex, wLength;
  } setup{buffer[0], buffer[1], static_cast<std::uint16_t>(buffer[2] | buffer[3] << 8),
          static_cast<std::uint16_t>(buffer[4] | buffer[5] << 8),
          static_cast<std::uint16_t>(buffer[6] | buffer[7] << 8)};
  ControlRequest r{setup.bRequestType, setup.bRequest, setup.wValue, setup.wIndex, {}};
  const bool in = (setup.bRequestType & 0x80) != 0;
  if (!in) {
    r.data.assign(buffer + kSetupBytes, buffer + kSetupBytes + setup.wLength);
  }
  requests.push_back(r);
  actual = 0;
  if (setup.bRequestType == 0x80 && setup.bRequest == 0x06) {  // GET_DESCRIPTOR
    std::vector<std::uint8_t> reply;
    const std::uint8_t kind = static_cast<std::uint8_t>(setup.wValue >> 8);
    const std::uint8_t index = static_cast<std::uint8_t>(setup.wValue & 0xFF);
    if (kind == 0x03 && index == 0) {
      reply = {0x04, 0x03, 0x09, 0x04};
    } else if (kind == 0x03 && index == 1) {
      reply = string_descriptor("Bitcraze AB");
    } else if (kind == 0x03 && index == 2) {
      reply = string_descriptor("Crazyradio PA USB Dongle");
    } else if (kind == 0x03 && index == 3) {
      reply = string_descriptor(options.serial);
    } else if (kind == 0x01) {
      reply = crazyradio_descriptors(options.bcd_device);
      reply.resize(18);
    } else {
      return -EPIPE;
    }
    const std::size_t n = std::min<std::size_t>(reply.size(), setup.wLength);
    std::memcpy(buffer + kSetupBytes, reply.data(), n);
    actual = static_cast<int>(n);
    return 0;
  }
  if (setup.bRequestType != 0x40) {
    return -EPIPE;
  }
  const bool radio2 = (options.bcd_device >> 8) >= 0x05 && (options.bcd_device >> 8) != 0x99;
  switch (setup.bRequest) {
    case 0x01:
      if (setup.wValue <= 125) {
        radio.channel = static_cast<std::uint8_t>(setup.wValue);
      }
      radio.inline_mode = false;
      break;
    case 0x02:
      if (setup.wLength == 5) {
        radio.address = 0;
        for (std::size_t i = 0; i < 5; ++i) {
          radio.address = (radio.address << 8) | r.data[i];
        }
      }
      radio.inline_mode = false;
      break;
    case 0x03:
      radio.datarate = static_cast<std::uint8_t>(setup.wValue);
      radio.inline_mode = false;
      break;
    case 0x04:
      radio.power = static_cast<std::uint8_t>(setup.wValue);
      break;
    case 0x05:
      radio.ard = static_cast<std::uint8_t>(setup.wValue);
      break;
    case 0x06:
      radio.arc = static_cast<std::uint8_t>(setup.wValue);
      break;
    case 0x10:
      radio.ack_enabled = setup.wValue != 0;
      radio.inline_mode = false;
      break;
    case 0x20:
      radio.cont_carrier = setup.wValue != 0;
      break;
    case 0x23:
      if (!radio2 || options.bcd_device < 0x0501 || setup.wValue > 1) {
        return -EPIPE;
      }
      radio.inline_mode = setup.wValue == 1;
      break;
    default:
      return -EPIPE;
  }
  return 0;
}

}  // namespace fbpf::tests
