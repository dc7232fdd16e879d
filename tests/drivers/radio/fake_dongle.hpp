// The behaviour half of the fake Crazyradio (fake_crazyradio.hpp; the usbdevfs and URB plumbing
// is in fake_crazyradio.cpp): what the dongle firmware answers to control requests and to radio
// packets (bulk OUT), and the vehicle behind it. The vehicle speaks safelink as the nRF51 does,
// and behind that is either the built-in simulated Crazyflie (echo, link source, version and
// arming queries) or, in bridge mode, a CRTP peer over UDP on 127.0.0.1 (one packet per
// datagram, header byte + payload, as drivers/radio/udp_link.cpp speaks).
// Thread context: none of its own; the fake calls it under its mutex.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "tests/drivers/radio/fake_crazyradio.hpp"

namespace fbpf::tests {

// Device, configuration, interface (vendor class) and the two bulk endpoints of a Crazyradio.
[[nodiscard]] std::vector<std::uint8_t> crazyradio_descriptors(std::uint16_t bcd_device);

// The Crazyflie's radio side: the nRF51's safelink, then the STM32's services or the UDP peer.
class FakeVehicle {
 public:
  // Bridge mode when bridge_udp_port != 0 (throws std::runtime_error without a socket).
  FakeVehicle(const FakeVehicleOptions& options, std::uint16_t bridge_udp_port);
  ~FakeVehicle();
  FakeVehicle(const FakeVehicle&) = delete;
  FakeVehicle& operator=(const FakeVehicle&) = delete;

  // One radio packet heard on the vehicle's channel, rate and address: the ack payload.
  std::vector<std::uint8_t> receive(const std::vector<std::uint8_t>& frame);
  // A packet for a later ack (after those already waiting).
  void queue_downlink(const crtp::Packet& packet) { queue_.push_back(packet); }
  [[nodiscard]] bool safelink() const { return safelink_; }
  // Packets accepted (safelink duplicates removed; no null packets), in order.
  [[nodiscard]] const std::vector<crtp::Packet>& accepted() const { return accepted_; }

  FakeVehicleOptions options;
  // Bridge mode: the peer's datagrams waiting for an ack, at most (the kernel's socket buffer
  // holds, then drops, the rest), as a Crazyflie's TX queue is bounded.
  static constexpr std::size_t kBridgeQueuePackets = 64;

 private:
  static constexpr std::uint8_t kUpBit = 0x08;  // safelink's sequence bits in the header
  static constexpr std::uint8_t kDownBit = 0x04;

  void deliver(const crtp::Packet& p);
  void answer(const crtp::Packet& p);  // the built-in Crazyflie's services
  void reply(std::uint8_t header, const std::vector<std::uint8_t>& data);
  void pull_from_peer();  // bridge mode: the peer's datagrams into the downlink queue
  std::vector<std::uint8_t> next_downlink(bool with_down_bit);

  int peer_fd_ = -1;  // bridge mode: a UDP socket connected to the peer
  bool safelink_ = false;
  std::uint8_t last_up_ = 1;  // up bit of the last accepted uplink
  std::uint8_t down_ = 1;     // down bit of the last downlink sent
  std::vector<std::uint8_t> last_downlink_{0xF3};
  std::deque<crtp::Packet> queue_;
  std::vector<crtp::Packet> accepted_;
};

// The dongle: its radio state as set by vendor requests or inline headers, and what it heard.
struct FakeDongle {
  explicit FakeDongle(FakeRadioOptions radio_options)
      : options(std::move(radio_options)), vehicle(options.vehicle, options.bridge_udp_port) {}

  // One bulk OUT (a radio packet, or in inline mode header + packet): the bulk IN answer the
  // dongle queues for it, or none (acks off, or a stalled IN the test asked for).
  std::optional<std::vector<std::uint8_t>> radio_packet(const std::uint8_t* bytes,
                                                        std::size_t size);
  // One control transfer, `buffer` = setup packet + data stage: the URB status (0, or -EPIPE
  // for a stall) and, for an IN request, the bytes written after the setup in `actual`.
  int control(std::uint8_t* buffer, int& actual);

  static constexpr std::size_t kSetupBytes = 8;
  static constexpr std::size_t kInlineHeaderBytes = 8;  // Crazyradio 2.0 inline mode

  FakeRadioOptions options;
  FakeRadioState radio;
  FakeVehicle vehicle;
  std::vector<ControlRequest> requests;
  std::vector<AirFrame> air;
  int bulk_outs = 0;
  int drop_acks = 0;
  int stall_in = 0;
  std::deque<std::vector<std::uint8_t>> forced_answers;
};

}  // namespace fbpf::tests
