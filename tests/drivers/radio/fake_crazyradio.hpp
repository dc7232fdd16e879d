// A behavioural fake Crazyradio for tests and benchmarks, served through umockdev
// (docs/testing.md): the real libusb finds a 1915:7777 device in a umockdev testbed, and
// every usbdevfs ioctl on its node comes here. The fake answers like the dongle firmware
// (vendor setup requests that set channel, address, rate, power, ARC, ARD, ack, inline mode;
// bulk OUT = one radio packet, bulk IN = status byte + ack payload) and carries a simulated
// Crazyflie that acks only on its own channel, rate and address, speaks safelink as the nRF51
// does, echoes 15:0, answers version and arming queries, and records what it accepted. Tests
// can drop acks, make IN transfers time out, and unplug and replug the dongle.
//
// Bridge mode (FakeRadioOptions::bridge_udp_port): the vehicle behind the nRF51 is a CRTP peer
// over UDP on 127.0.0.1 (one packet per datagram, as a udp:// link speaks; a simulated world or
// tests/drivers/radio/udp_crazyflie.hpp) instead of the built-in services. Every packet the
// vehicle accepts is forwarded as one datagram, with the safelink sequence bits cleared; null
// packets (0xFF, 0xF3) and the safelink switch only pull the downlink; each ack carries the
// oldest datagram the peer sent back and no ack has carried yet (or is empty). So a radio://
// link under umockdev reaches the same peer a udp:// link would, with the dongle's air log in
// between.
//
// Needs the umockdev preload (run under umockdev-wrapper); available() says whether it is there.
// Thread context: the test thread calls the public functions; the ioctl handler runs on
// umockdev's worker thread; a mutex joins them (test code: locks are fine here).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/proto/crtp/packet.hpp"

namespace fbpf::tests {

namespace crtp = core::proto::crtp;

// One vendor or standard control request as the dongle received it.
struct ControlRequest {
  std::uint8_t request_type = 0;
  std::uint8_t request = 0;
  std::uint16_t value = 0;
  std::uint16_t index = 0;
  std::vector<std::uint8_t> data;
  friend bool operator==(const ControlRequest&, const ControlRequest&) = default;
};

struct FakeVehicleOptions {
  std::uint8_t channel = 80;
  std::uint8_t datarate = 2;  // 0 = 250K, 1 = 1M, 2 = 2M
  std::uint64_t address = 0xE7E7E7E7E7;
  int protocol_version = 12;
  std::string firmware = "2026.04";
  std::uint8_t retries = 1;  // hardware retransmissions reported in each ack
};

struct FakeRadioOptions {
  std::uint16_t bcd_device = 0x9955;  // PA dev firmware; 0x0504 = Crazyradio 2.0 fw 5.4
  std::string serial = "FBPF0001";
  FakeVehicleOptions vehicle;
  // Each bulk OUT takes this much longer before the dongle answers: a slow link (benchmarks).
  std::int64_t bulk_out_delay_us = 0;
  // Bridge mode: the vehicle is the CRTP peer at udp://127.0.0.1:port (0 = the built-in one).
  std::uint16_t bridge_udp_port = 0;
};

// The dongle's radio state as set by vendor requests (or inline headers).
struct FakeRadioState {
  std::uint8_t channel = 2;
  std::uint8_t datarate = 2;
  std::uint64_t address = 0xE7E7E7E7E7;
  std::uint8_t power = 3;
  std::uint8_t arc = 3;
  std::uint8_t ard = 0xA0;
  bool ack_enabled = true;
  bool cont_carrier = false;
  bool inline_mode = false;
};

// One frame sent over the air, stamped (CLOCK_MONOTONIC) when its bulk OUT reached the fake.
struct AirFrame {
  std::int64_t t_ns = 0;
  std::vector<std::uint8_t> bytes;
};

// The usbdevfs ioctls the fake answered: each is one round trip through umockdev's socket.
struct FakeIoctlCounts {
  std::uint64_t total = 0;
  std::uint64_t submits = 0;      // USBDEVFS_SUBMITURB (control, bulk OUT, bulk IN)
  std::uint64_t reaps = 0;        // REAPURB / REAPURBNDELAY that handed back a URB
  std::uint64_t empty_reaps = 0;  // ... that found none (EAGAIN): libusb polling the node
};

class FakeCrazyradio {
 public:
  // True when the umockdev preload is active (LD_PRELOAD names libumockdev-preload).
  [[nodiscard]] static bool available();

  explicit FakeCrazyradio(FakeRadioOptions options = {});
  ~FakeCrazyradio();
  FakeCrazyradio(const FakeCrazyradio&) = delete;
  FakeCrazyradio& operator=(const FakeCrazyradio&) = delete;

  // Every control request since creation (or the last clear).
  [[nodiscard]] std::vector<ControlRequest> control_requests() const;
  // Only the vendor OUT requests (bmRequestType 0x40), the dongle's configuration.
  [[nodiscard]] std::vector<ControlRequest> vendor_requests() const;
  void clear_requests();
  [[nodiscard]] FakeRadioState radio_state() const;

  // Every frame sent over the air on the vehicle's channel/rate/address, as sent (with the
  // safelink bits), duplicates and null packets included.
  [[nodiscard]] std::vector<std::vector<std::uint8_t>> air_frames() const;
  // The same frames with the time each bulk OUT arrived.
  [[nodiscard]] std::vector<AirFrame> air_log() const;
  // Packets the vehicle accepted (safelink duplicates removed; no null packets); in bridge mode,
  // those forwarded to the peer.
  [[nodiscard]] std::vector<crtp::Packet> accepted() const;
  [[nodiscard]] bool vehicle_safelink() const;
  [[nodiscard]] int bulk_out_count() const;
  [[nodiscard]] FakeIoctlCounts ioctl_counts() const;
  // The dongle's device node in the testbed (open it under the preload to reach the fake).
  [[nodiscard]] static const char* device_node();

  // The next `n` packets reach the vehicle but their acks are lost.
  void drop_acks(int n);
  // The next `n` bulk IN transfers get no answer at all (libusb times out).
  void stall_in(int n);
  // The next bulk IN answers carry these bytes instead of the dongle's status and ack (garbage,
  // oversize or empty transfers), one per packet sent.
  void answer_in_with(std::vector<std::vector<std::uint8_t>> answers);
  // Puts a packet in the vehicle's downlink queue (sent in a later ack; in bridge mode, in the
  // order it came among the peer's datagrams the vehicle has read).
  void queue_downlink(const crtp::Packet& packet);
  // Moves the vehicle (it then acks only on the new settings).
  void set_vehicle(const FakeVehicleOptions& vehicle);

  // Hotplug: removal sends the "remove" uevent and fails every later transfer with ENODEV;
  // replug adds a fresh dongle (default radio state) at the same place.
  void unplug();
  void replug();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbpf::tests
