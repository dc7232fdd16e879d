// The fake Crazyradio in bridge mode: the real RadioLink (libusb, safelink) through the fake
// dongle (umockdev) to a CRTP peer over UDP on loopback, first a bare socket (the exact bytes
// both ways), then the simulated Crazyflie of udp_crazyflie.hpp (probe, echo, and 100 Hz
// setpoints from the radio thread). Waits are bounded by counts, never asserted in time.
#include <algorithm>
#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/downlink.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/link_tools.hpp"
#include "drivers/radio/radio_link.hpp"
#include "drivers/radio/radio_worker.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/drivers/radio/radio_traffic.hpp"
#include "tests/drivers/radio/udp_crazyflie.hpp"
#include "tests/support/loopback_udp.hpp"

using namespace fbpf::drivers::radio;
using fbpf::tests::FakeCrazyradio;
using fbpf::tests::UdpCrazyflie;
namespace crtp = fbpf::core::proto::crtp;
using Bytes = std::vector<std::uint8_t>;

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr int kPeerWaitMs = 5000;

class CrazyradioBridgeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!FakeCrazyradio::available()) {
      GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
    }
  }

  static std::unique_ptr<RadioLink> open(const char* uri) {
    RadioLinkOptions o;
    o.uri = std::get<RadioUri>(*parse_link_uri(uri));
    o.timeouts.in_ms = 500;
    auto link = RadioLink::open(o, fbpf::drivers::platform::now_ns());
    EXPECT_TRUE(link) << link.error().message;
    return link ? std::move(*link) : nullptr;
  }
};

Bytes frame(const crtp::Packet& p) {
  Bytes out(p.frame_size());
  p.write_frame(out);
  return out;
}

// Null packets until one ack carries a downlink packet (at most 50): it, or nothing.
std::optional<crtp::Packet> poll_downlink(Link& link) {
  for (int i = 0; i < 50; ++i) {
    const Exchange e = link.exchange(crtp::null_packet(), fbpf::drivers::platform::now_ns());
    if (e.has_downlink) {
      return e.downlink;
    }
  }
  return std::nullopt;
}

// A bare UDP peer behind the bridged fake, reached over `uri`: null polls and the safelink switch
// stay on the radio side; a setpoint arrives as one datagram with `header` (its link bits as
// the nRF51 leaves them); the peer's datagrams come back in later acks, oldest first, and a
// datagram that fits no ack is dropped.
void check_bytes_both_ways(const char* uri, std::uint8_t header) {
  fbpf::test::LoopbackUdpSocket peer;
  ASSERT_TRUE(peer.bound());
  FakeCrazyradio fake({.bridge_udp_port = peer.port()});
  RadioLinkOptions o;
  o.uri = std::get<RadioUri>(*parse_link_uri(uri));
  o.timeouts.in_ms = 500;
  auto link = RadioLink::open(o, fbpf::drivers::platform::now_ns());
  ASSERT_TRUE(link) << link.error().message;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ((*link)->exchange(crtp::null_packet(), i).error, LinkError::kNone);
  }
  const crtp::Packet setpoint = crtp::encode_legacy_setpoint({.thrust = 1234});
  ASSERT_EQ((*link)->exchange(setpoint, 3).error, LinkError::kNone);
  Bytes got(64);
  sockaddr_in from{};
  got.resize(peer.receive(got, kPeerWaitMs, from));
  Bytes expected = frame(setpoint);
  expected[0] = header;
  EXPECT_EQ(got, expected) << "the first datagram is the setpoint: nulls are not forwarded";

  peer.send_to(Bytes{}, from);          // empty: fits no ack
  peer.send_to(Bytes(40, 0xAA), from);  // oversize
  peer.send_to(Bytes{0x00, 'h', 'i'}, from);
  peer.send_to(Bytes{0x00, 'y', 'o'}, from);
  std::vector<std::string> lines;
  for (int i = 0; i < 2; ++i) {
    const auto down = poll_downlink(**link);
    ASSERT_TRUE(down) << "downlink " << i;
    const auto text = crtp::decode_console(*down);
    lines.emplace_back(text ? *text : "?");
  }
  EXPECT_EQ(lines, (std::vector<std::string>{"hi", "yo"}));
  EXPECT_FALSE(poll_downlink(**link)) << "then empty acks";
  EXPECT_EQ(fake.accepted().size(), 1U);
}

}  // namespace

TEST_F(CrazyradioBridgeTest, ForwardsPacketsWithTheSafelinkBitsCleared) {
  check_bytes_both_ways("radio://0/80/2M/E7E7E7E7E7", 0x30);
}

TEST_F(CrazyradioBridgeTest, ForwardsPacketsUnchangedWithoutSafelink) {
  check_bytes_both_ways("radio://0/80/2M/E7E7E7E7E7?safelink=0", 0x3C);
}

// The link tools through the bridge reach the UDP Crazyflie, not the fake's own: it alone
// answers the device type, and counts the requests.
TEST_F(CrazyradioBridgeTest, ProbeAndEchoReachTheUdpCrazyflie) {
  UdpCrazyflie cf;
  FakeCrazyradio fake({.bridge_udp_port = cf.port()});
  auto link = open("radio://0/80/2M/E7E7E7E7E7");
  ASSERT_TRUE(link);
  EXPECT_TRUE(link->counters().safelink);
  const CrazyflieIdentity id = probe_protocol(*link, {.timeout_ns = 5000 * kMs});
  EXPECT_TRUE(id.crazyflie_banner);
  EXPECT_EQ(id.protocol_version, 12);
  EXPECT_EQ(id.firmware, "2026.04");
  EXPECT_EQ(id.device_type, "CF2.1");
  const auto round_trip = echo_round_trip(*link, 7, {.timeout_ns = 5000 * kMs});
  ASSERT_TRUE(round_trip);
  EXPECT_GT(*round_trip, 0);
  EXPECT_EQ(cf.requests(), 5) << "banner, three version queries, one echo";
}

// fbpfd's setpoint stream through the radio thread, the bridged fake and the UDP Crazyflie: every
// setpoint the worker counts as sent is one the peer counts, in order, and the dongle's air log
// has each with the commander's bytes.
TEST_F(CrazyradioBridgeTest, WorkerSetpointsAt100HzReachTheUdpCrazyflie) {
  UdpCrazyflie cf;
  FakeCrazyradio fake({.bridge_udp_port = cf.port()});
  auto link = open("radio://0/80/2M/E7E7E7E7E7");
  ASSERT_TRUE(link);
  RadioWorker worker(std::move(link));
  ASSERT_TRUE(worker.start());
  const fbpf::tests::TrafficResult r =
      run_traffic(fake, worker, {.ticks = 100, .with_poses = false});
  worker.stop();
  const LinkStatus& s = r.status;
  ASSERT_TRUE(r.drained);
  EXPECT_EQ(s.setpoints_sent + s.setpoints_overwritten + s.setpoints_superseded, 100U);
  EXPECT_EQ(s.setpoints_dropped, 0U);
  ASSERT_EQ(r.setpoints_accepted.size(), s.setpoints_sent);
  EXPECT_TRUE(std::is_sorted(r.setpoints_accepted.begin(), r.setpoints_accepted.end()));
  EXPECT_EQ(r.setpoints_accepted.back(), 100);
  EXPECT_EQ(r.setpoint_out_ns.size(), s.setpoints_sent);
  for (int i = 0; i < 5000 && cf.setpoints() < static_cast<int>(s.setpoints_sent); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(cf.setpoints(), static_cast<int>(s.setpoints_sent));
  EXPECT_EQ(cf.commander_log(), "S");
  // The bytes on the air: the legacy commander (port 3 channel 0) with the safelink bits.
  std::size_t setpoint_frames = 0;
  for (const fbpf::tests::AirFrame& f : fake.air_log()) {
    const auto p = crtp::packet_from_frame(f.bytes);
    ASSERT_TRUE(p);
    if (const auto sp = crtp::decode_legacy_setpoint(*p)) {
      ++setpoint_frames;
      Bytes want = frame(crtp::encode_legacy_setpoint({.thrust = sp->thrust}));
      Bytes seen = f.bytes;
      want[0] &= crtp::kNullHeader & ~crtp::kLinkBitsMask;  // all but the link bits
      seen[0] &= crtp::kNullHeader & ~crtp::kLinkBitsMask;
      EXPECT_EQ(seen, want);
      EXPECT_EQ(seen[0], 0x30);
    }
  }
  EXPECT_EQ(setpoint_frames, r.setpoint_frames);
  EXPECT_GE(setpoint_frames, s.setpoints_sent);
}
