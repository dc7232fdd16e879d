// The Crazyradio driver through the real libusb against the fake dongle (umockdev): enumeration,
// the exact setup request sequence, streaming, no-ack, timeout, safelink and hot-unplug/replug.
// Runs under umockdev-wrapper (CTest does that); skips with the reason otherwise.
#include "drivers/radio/crazyradio.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/downlink.hpp"
#include "core/proto/crtp/service.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/radio_link.hpp"
#include "drivers/radio/radio_worker.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/drivers/radio/radio_traffic.hpp"

using namespace fbpf::drivers::radio;
using fbpf::tests::ControlRequest;
using fbpf::tests::FakeCrazyradio;
namespace crtp = fbpf::core::proto::crtp;
using Bytes = std::vector<std::uint8_t>;

namespace {

constexpr std::int64_t kSecond = fbpf::core::kNsPerS;

class CrazyradioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!FakeCrazyradio::available()) {
      GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
    }
  }

  // Generous IN timeout: the fake answers through a socket on a shared, noisy machine.
  static RadioLinkOptions options(const char* uri) {
    RadioLinkOptions o;
    o.uri = std::get<RadioUri>(*parse_link_uri(uri));
    o.timeouts.in_ms = 500;
    return o;
  }
};

ControlRequest vendor(std::uint8_t request, std::uint16_t value, Bytes data = {}) {
  return {0x40, request, value, 0, std::move(data)};
}

Bytes frame(const crtp::Packet& p) {
  Bytes out(p.frame_size());
  p.write_frame(out);
  return out;
}

}  // namespace

TEST_F(CrazyradioTest, EnumeratesWithSerialAndVersion) {
  FakeCrazyradio fake({.bcd_device = 0x9955, .serial = "FBPF0042"});
  auto usb = UsbContext::create();
  ASSERT_TRUE(usb);
  auto dongles = Crazyradio::list(**usb);
  ASSERT_TRUE(dongles) << dongles.error().message;
  ASSERT_EQ(dongles->size(), 1U);
  const DongleInfo& d = dongles->front();
  EXPECT_EQ(d.serial, "FBPF0042");
  EXPECT_EQ(d.bcd_device, 0x9955);
  EXPECT_EQ(d.version.kind, DongleKind::kPa);
  EXPECT_EQ(d.version.major, 99);
  EXPECT_EQ(d.version.minor, 55);
  EXPECT_FALSE(d.version.inline_mode);
}

TEST(CrazyradioVersion, FromBcdDevice) {
  EXPECT_EQ(version_from_bcd(0x0053).kind, DongleKind::kPa);
  EXPECT_EQ(version_from_bcd(0x0302).kind, DongleKind::kRadio2);  // CR2 fw 1.x reports 3.2
  EXPECT_FALSE(version_from_bcd(0x0302).inline_mode);
  EXPECT_FALSE(version_from_bcd(0x0500).inline_mode);
  EXPECT_TRUE(version_from_bcd(0x0501).inline_mode);
  EXPECT_TRUE(version_from_bcd(0x0504).inline_mode);
  EXPECT_FALSE(version_from_bcd(0x9955).inline_mode);
  EXPECT_FALSE(version_from_bcd(0x0020).supported);
}

TEST_F(CrazyradioTest, ConfiguresWithTheExactSequenceAndOnlyOnChange) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7?safelink=0"), 0);
  ASSERT_TRUE(link) << link.error().message;
  const std::vector<ControlRequest> expected = {
      vendor(0x03, 2),                                  // data rate 2M
      vendor(0x01, 80),                                 // channel
      vendor(0x20, 0),                                  // continuous carrier off
      vendor(0x02, 0, {0xE7, 0xE7, 0xE7, 0xE7, 0xE7}),  // address, MSB first
      vendor(0x04, 3),                                  // 0 dBm
      vendor(0x06, 3),                                  // ARC
      vendor(0x05, 0xA0),                               // ARD: 32-byte ack payload
      vendor(0x10, 1),                                  // ack on
  };
  EXPECT_EQ(fake.vendor_requests(), expected);
  // Packets do not reconfigure.
  fake.clear_requests();
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ((*link)->exchange(crtp::null_packet(), i).error, LinkError::kNone);
  }
  EXPECT_TRUE(fake.vendor_requests().empty());
}

TEST_F(CrazyradioTest, SendsOnlyTheSettingThatChanged) {
  FakeCrazyradio fake;
  auto usb = UsbContext::create();
  ASSERT_TRUE(usb);
  auto radio = Crazyradio::open(**usb, RadioUri{});
  ASSERT_TRUE(radio) << radio.error().message;
  RadioSettings s;
  ASSERT_EQ((*radio)->configure(s), LinkError::kNone);
  fake.clear_requests();
  ASSERT_EQ((*radio)->configure(s), LinkError::kNone);
  EXPECT_TRUE(fake.vendor_requests().empty());
  s.channel = 42;
  ASSERT_EQ((*radio)->configure(s), LinkError::kNone);
  s.address = 0x0102030405;
  ASSERT_EQ((*radio)->configure(s), LinkError::kNone);
  const std::vector<ControlRequest> expected = {vendor(0x01, 42), vendor(0x02, 0, {1, 2, 3, 4, 5})};
  EXPECT_EQ(fake.vendor_requests(), expected);
  EXPECT_EQ(fake.radio_state().channel, 42);
  EXPECT_EQ(fake.radio_state().address, 0x0102030405U);
}

TEST_F(CrazyradioTest, Radio2UsesInlineMode) {
  FakeCrazyradio fake({.bcd_device = 0x0504});
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7?safelink=0"), 0);
  ASSERT_TRUE(link) << link.error().message;
  EXPECT_TRUE((*link)->inline_mode());
  const std::vector<ControlRequest> expected = {vendor(0x20, 0), vendor(0x04, 3), vendor(0x06, 3),
                                                vendor(0x05, 0xA0), vendor(0x23, 1)};
  EXPECT_EQ(fake.vendor_requests(), expected);
  const auto sp = crtp::encode_legacy_setpoint({.thrust = 0});
  const Exchange e = (*link)->exchange(sp, 0);
  EXPECT_EQ(e.error, LinkError::kNone);
  EXPECT_EQ(e.status.retries, 1);
  EXPECT_TRUE(fake.radio_state().inline_mode);
  EXPECT_EQ(fake.radio_state().channel, 80);  // from the inline header
  ASSERT_EQ(fake.accepted().size(), 1U);
  EXPECT_EQ(fake.accepted()[0], sp);
}

TEST_F(CrazyradioTest, Radio2WithOldFirmwareStaysLegacy) {
  FakeCrazyradio fake({.bcd_device = 0x0500});
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7?safelink=0"), 0);
  ASSERT_TRUE(link);
  EXPECT_FALSE((*link)->inline_mode());
  EXPECT_EQ(fake.vendor_requests().size(), 8U);
}

TEST_F(CrazyradioTest, NoAckOffTheVehiclesChannel) {
  FakeCrazyradio fake;  // the vehicle listens on channel 80
  auto link = RadioLink::open(options("radio://0/81/2M/E7E7E7E7E7?safelink=0"), 0);
  ASSERT_TRUE(link);
  const Exchange e = (*link)->exchange(crtp::null_packet(), 0);
  EXPECT_EQ(e.error, LinkError::kNoAck);
  EXPECT_FALSE(e.status.acked);
  EXPECT_EQ((*link)->counters().no_ack, 1U);
  EXPECT_EQ((*link)->counters().ack_rate, 0.0F);
  // A wrong address is not heard either.
  auto other = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E8?safelink=0"), 0);
  ASSERT_TRUE(other);
  EXPECT_EQ((*other)->exchange(crtp::null_packet(), 0).error, LinkError::kNoAck);
  EXPECT_TRUE(fake.air_frames().empty());
}

TEST_F(CrazyradioTest, InTimeoutIsReportedAndTheLinkRecovers) {
  FakeCrazyradio fake;
  RadioLinkOptions o = options("radio://0/80/2M/E7E7E7E7E7?safelink=0");
  o.timeouts.in_ms = 50;
  auto link = RadioLink::open(o, 0);
  ASSERT_TRUE(link);
  fake.stall_in(1);
  EXPECT_EQ((*link)->exchange(crtp::null_packet(), 0).error, LinkError::kTimeout);
  EXPECT_EQ((*link)->counters().timeouts, 1U);
  EXPECT_EQ((*link)->exchange(crtp::null_packet(), 1).error, LinkError::kNone);
  EXPECT_EQ((*link)->counters().consecutive_failures, 0U);
}

TEST_F(CrazyradioTest, SafelinkHandshakeSequenceBitsAndResend) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7"), 0);
  ASSERT_TRUE(link);
  EXPECT_TRUE((*link)->counters().safelink);
  EXPECT_TRUE(fake.vehicle_safelink());
  const auto a = crtp::encode_legacy_setpoint({.thrust = 1});
  const auto b = crtp::encode_legacy_setpoint({.thrust = 2});
  ASSERT_EQ((*link)->exchange(a, 0).error, LinkError::kNone);
  // The ack of b is lost: the link reports it, the caller resends the same bytes, and the
  // vehicle drops the duplicate.
  fake.drop_acks(1);
  EXPECT_EQ((*link)->exchange(b, 1).error, LinkError::kNoAck);
  EXPECT_EQ((*link)->exchange(b, 2).error, LinkError::kNone);
  ASSERT_EQ((*link)->exchange(a, 3).error, LinkError::kNone);
  const auto air = fake.air_frames();
  ASSERT_EQ(air.size(), 5U);  // handshake, a, b, b again, a
  EXPECT_EQ(air[0], (Bytes{0xFF, 0x05, 0x01}));
  EXPECT_EQ(air[1][0], 0x30);  // up 0, down 0
  EXPECT_EQ(air[2][0], 0x3C);  // up 1, down 1
  EXPECT_EQ(air[3], air[2]);   // resent unchanged
  EXPECT_EQ(air[4][0], 0x30);
  const auto accepted = fake.accepted();
  ASSERT_EQ(accepted.size(), 3U);  // a, b once, a
  EXPECT_EQ(crtp::decode_legacy_setpoint(accepted[1])->thrust, 2);
}

TEST_F(CrazyradioTest, SafelinkDownlinkIsDeliveredOnceEvenWhenAnAckIsLost) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7"), 0);
  ASSERT_TRUE(link);
  // An echo comes back in the ack of a later packet: poll with null packets.
  const std::uint8_t payload[] = {0xAB, 0xCD};
  ASSERT_EQ((*link)->exchange(crtp::encode_echo(payload), 0).error, LinkError::kNone);
  int echoes = 0;
  fake.drop_acks(1);  // the ack that carries the echo is lost the first time
  for (int i = 0; i < 6; ++i) {
    const Exchange e = (*link)->exchange(crtp::null_packet(), i + 1);
    if (e.has_downlink) {
      const auto echoed = *crtp::decode_echo(e.downlink);
      EXPECT_EQ(Bytes(echoed.begin(), echoed.end()), (Bytes{0xAB, 0xCD}));
      ++echoes;
    }
  }
  EXPECT_EQ(echoes, 1);
}

TEST_F(CrazyradioTest, GarbageFromTheDongleIsAnErrorAndCounted) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7?safelink=0"), 0);
  ASSERT_TRUE(link);
  // An empty IN transfer, a payload longer than an ack can be, and a payload without the ack
  // bit: each is a bad response, never a downlink packet; the next packet goes through.
  fake.answer_in_with({{}, Bytes(40, 0x11), {0x00, 0xFC, 0x01}});
  for (int i = 0; i < 3; ++i) {
    const Exchange e = (*link)->exchange(crtp::null_packet(), i);
    EXPECT_EQ(e.error, LinkError::kBadResponse) << i;
    EXPECT_FALSE(e.has_downlink) << i;
  }
  EXPECT_EQ((*link)->counters().bad_responses, 3U);
  EXPECT_EQ((*link)->counters().consecutive_failures, 3U);
  EXPECT_EQ((*link)->exchange(crtp::null_packet(), 3).error, LinkError::kNone);
  EXPECT_EQ((*link)->counters().consecutive_failures, 0U);
  EXPECT_EQ((*link)->counters().downlink_packets, 0U);
}

TEST_F(CrazyradioTest, WithoutSafelinkWhenAsked) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7?safelink=0"), 0);
  ASSERT_TRUE(link);
  EXPECT_FALSE((*link)->counters().safelink);
  EXPECT_FALSE(fake.vehicle_safelink());
  ASSERT_EQ((*link)->exchange(crtp::encode_stop_setpoint(), 0).error, LinkError::kNone);
  EXPECT_EQ(fake.air_frames().back(), frame(crtp::encode_stop_setpoint()));  // cflib's 0x7C
}

TEST_F(CrazyradioTest, VersionQueryAndQuality) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7"), 0);
  ASSERT_TRUE(link);
  ASSERT_EQ(
      (*link)->exchange(crtp::encode_version_request(crtp::VersionCommand::kProtocol), 0).error,
      LinkError::kNone);
  int version = -1;
  for (int i = 0; i < 5 && version < 0; ++i) {
    const Exchange e = (*link)->exchange(crtp::null_packet(), i);
    if (e.has_downlink) {
      auto v = crtp::decode_protocol_version(e.downlink);
      version = v ? *v : -2;
    }
  }
  EXPECT_EQ(version, 12);
  // Every ack reports one retry: quality (10 - 1) * 10.
  EXPECT_FLOAT_EQ((*link)->counters().link_quality_pct, 90.0F);
  EXPECT_FLOAT_EQ((*link)->counters().ack_rate, 1.0F);
}

TEST_F(CrazyradioTest, WorkerStreamsSetpointsAndReadsAcks) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://0/80/2M/E7E7E7E7E7"), 0);
  ASSERT_TRUE(link);
  WorkerOptions wo;
  wo.poll_period_ns = 2'000'000;
  RadioWorker worker(std::move(*link), wo);
  ASSERT_TRUE(worker.start());
  // 50 setpoints; each is sent once it is the newest (some may be superseded: that is the
  // latest-value contract). The last one must arrive.
  for (std::uint16_t thrust = 1; thrust <= 50; ++thrust) {
    worker.publish_setpoint(crtp::encode_legacy_setpoint({.thrust = thrust}),
                            fbpf::drivers::platform::now_ns());
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const auto pose = crtp::encode_echo(std::vector<std::uint8_t>{9});
  ASSERT_TRUE(worker.enqueue(pose));
  crtp::Packet down;
  bool echoed = false;
  for (int i = 0; i < 5000 && !echoed; ++i) {
    echoed = worker.pop_downlink(down) && down.is(crtp::Port::kLink, 0);
    if (!echoed) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  EXPECT_TRUE(echoed);
  worker.stop();
  const auto accepted = fake.accepted();
  std::uint16_t last_thrust = 0;
  std::size_t setpoints = 0;
  for (const auto& p : accepted) {
    if (auto s = crtp::decode_legacy_setpoint(p)) {
      EXPECT_GT(s->thrust, last_thrust) << "setpoints arrive in order, none twice";
      last_thrust = s->thrust;
      ++setpoints;
    }
  }
  EXPECT_EQ(last_thrust, 50);
  const LinkStatus status = worker.status();
  EXPECT_EQ(status.setpoints_sent, setpoints);
  EXPECT_GT(status.counters.acked, setpoints);  // null polls too
  EXPECT_EQ(status.counters.no_ack, 0U);
}

namespace {

// Issue 8 point 5, the mechanism (bench_radio measures the rates and times): 100 Hz setpoints
// plus 100 Hz external poses, both newest-only, through the radio thread with safelink, on a PA
// and on a Crazyradio 2.0 in inline mode. Every setpoint and every pose is sent, overwritten or
// superseded (never dropped on a good link), and those sent reach the vehicle once each, in
// order, the newest last.

void check_traffic_at_100hz(std::uint16_t bcd_device, const RadioLinkOptions& link_options) {
  FakeCrazyradio fake({.bcd_device = bcd_device});
  auto link = RadioLink::open(link_options, 0);
  ASSERT_TRUE(link);
  RadioWorker worker(std::move(*link));
  ASSERT_TRUE(worker.start());
  const fbpf::tests::TrafficResult r = run_traffic(fake, worker, {.ticks = 40});
  worker.stop();
  const LinkStatus& s = r.status;
  ASSERT_TRUE(r.drained) << "sent " << s.setpoints_sent << " overwritten "
                         << s.setpoints_overwritten << " poses " << s.poses_sent;
  EXPECT_EQ(r.setpoints_published, 40);
  EXPECT_EQ(
      s.setpoints_sent + s.setpoints_overwritten + s.setpoints_superseded + s.setpoints_dropped,
      40U);
  EXPECT_EQ(s.setpoints_dropped, 0U);
  // One age per setpoint taken from the cell, whatever became of it.
  EXPECT_EQ(worker.setpoint_age().count(),
            s.setpoints_sent + s.setpoints_superseded + s.setpoints_dropped);
  // The vehicle got the sent setpoints once each, in order, the newest last.
  ASSERT_EQ(r.setpoints_accepted.size(), s.setpoints_sent);
  EXPECT_TRUE(std::is_sorted(r.setpoints_accepted.begin(), r.setpoints_accepted.end()));
  EXPECT_EQ(std::adjacent_find(r.setpoints_accepted.begin(), r.setpoints_accepted.end()),
            r.setpoints_accepted.end());
  EXPECT_EQ(r.setpoints_accepted.back(), 40);
  EXPECT_EQ(r.setpoint_out_ns.size(), s.setpoints_sent);
  // Poses: the same rule.
  EXPECT_EQ(r.poses_published, 40);
  EXPECT_EQ(s.poses_sent + s.poses_overwritten + s.poses_superseded + s.poses_dropped, 40U);
  EXPECT_EQ(s.poses_dropped, 0U);
  ASSERT_EQ(r.poses_accepted.size(), s.poses_sent);
  for (std::size_t i = 1; i < r.poses_accepted.size(); ++i) {
    EXPECT_LT(r.poses_accepted[i - 1], r.poses_accepted[i]);
  }
  ASSERT_FALSE(r.poses_accepted.empty());
  EXPECT_EQ(r.poses_accepted.back(), 40);
  EXPECT_EQ(r.pose_out_ns.size(), s.poses_sent);
  EXPECT_GE(r.pose_frames, s.poses_sent);
  EXPECT_EQ(s.packets_sent + s.packets_dropped + s.enqueue_rejected, 0U);
  EXPECT_GE(r.acks, s.setpoints_sent + s.poses_sent);
  EXPECT_EQ(s.counters.no_ack, 0U);
  EXPECT_EQ(s.last_error, LinkError::kNone);
  EXPECT_EQ(r.publish_ns.size(), 40U);
  EXPECT_EQ(r.pose_publish_ns.size(), 40U);
}

}  // namespace

TEST_F(CrazyradioTest, WorkerCarriesSetpointsAndPosesAt100Hz) {
  check_traffic_at_100hz(0x9955, options("radio://0/80/2M/E7E7E7E7E7"));
}

TEST_F(CrazyradioTest, WorkerCarriesSetpointsAndPosesAt100HzInline) {
  check_traffic_at_100hz(0x0504, options("radio://0/80/2M/E7E7E7E7E7"));
}

TEST_F(CrazyradioTest, HotUnplugIsReportedAndReplugReopens) {
  FakeCrazyradio fake;
  RadioLinkOptions o = options("radio://0/80/2M/E7E7E7E7E7");
  o.reopen_period_ns = 0;
  auto link = RadioLink::open(o, 0);
  ASSERT_TRUE(link);
  ASSERT_EQ((*link)->exchange(crtp::null_packet(), 0).error, LinkError::kNone);
  fake.unplug();
  Exchange e = (*link)->exchange(crtp::null_packet(), kSecond);
  EXPECT_NE(e.error, LinkError::kNone);
  // Until the dongle returns every exchange says disconnected (or fails to reopen) at once.
  for (int i = 0; i < 3; ++i) {
    e = (*link)->exchange(crtp::null_packet(), 2 * kSecond + i);
    EXPECT_EQ(e.error, LinkError::kDisconnected);
  }
  EXPECT_FALSE((*link)->counters().connected);
  EXPECT_GE((*link)->counters().disconnects, 1U);
  fake.clear_requests();
  fake.replug();
  // libusb learns of the new device from the uevent on its own thread: retry a bounded number
  // of times (a count, not a time assertion).
  bool back = false;
  for (int i = 0; i < 500 && !back; ++i) {
    back = (*link)->exchange(crtp::null_packet(), 3 * kSecond + i).error == LinkError::kNone;
    if (!back) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ASSERT_TRUE(back);
  EXPECT_TRUE((*link)->counters().connected);
  EXPECT_EQ((*link)->counters().reopens, 1U);
  EXPECT_EQ(fake.vendor_requests().size(), 8U) << "reconfigured from scratch";
  EXPECT_TRUE(fake.vehicle_safelink());
}

TEST_F(CrazyradioTest, OpenFailsCleanlyWithoutTheDongle) {
  FakeCrazyradio fake;
  auto link = RadioLink::open(options("radio://1/80"), 0);  // only dongle 0 exists
  ASSERT_FALSE(link);
  EXPECT_NE(link.error().message.find("no Crazyradio number 1"), std::string::npos)
      << link.error().message;
  auto by_serial = RadioLink::open(options("radio://NOPE/80"), 0);
  EXPECT_FALSE(by_serial);
}

// `radio://*/...` (crazyflie-link-cpp's "any dongle") opens the first free one; a serial in
// lower case (as people copy it) finds the dongle as cflib's upper-case comparison does.
TEST_F(CrazyradioTest, AnyDongleAndSerialInEitherCase) {
  FakeCrazyradio fake({.serial = "FBPF00AB"});
  auto any = RadioLink::open(options("radio://*/80/2M/E7E7E7E7E7"), 0);
  ASSERT_TRUE(any) << any.error().message;
  EXPECT_EQ(any.value()->dongle().serial, "FBPF00AB");
  any.value().reset();
  auto lower = RadioLink::open(options("radio://fbpf00ab/80"), 0);
  ASSERT_TRUE(lower) << lower.error().message;
  EXPECT_EQ(lower.value()->dongle().serial, "FBPF00AB");
}
