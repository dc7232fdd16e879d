// The link tools through the real links: request-reply, the protocol probe and the echo over UDP
// against a simulated Crazyflie on loopback, and the probe and the channel scan through the real
// libusb against the fake Crazyradio (umockdev; those tests skip without the preload).
#include "drivers/radio/link_tools.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/crtp/downlink.hpp"
#include "core/proto/crtp/service.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/open_link.hpp"
#include "drivers/radio/radio_link.hpp"
#include "drivers/radio/radio_worker.hpp"
#include "drivers/radio/udp_link.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/drivers/radio/udp_crazyflie.hpp"

using namespace fbpf::drivers::radio;
using fbpf::tests::FakeCrazyradio;
using fbpf::tests::UdpCrazyflie;
namespace crtp = fbpf::core::proto::crtp;

namespace {

constexpr std::int64_t kMs = 1'000'000;

std::unique_ptr<Link> udp_link(const UdpCrazyflie& cf) {
  auto link = open_link(cf.uri(), {}, 0);
  EXPECT_TRUE(link) << link.error().message;
  return link ? std::move(*link) : nullptr;
}

bool is_protocol_reply(const crtp::Packet& p) {
  return static_cast<bool>(crtp::decode_protocol_version(p));
}

}  // namespace

TEST(LinkTools, ProbeOverUdpReadsTheWholeIdentity) {
  UdpCrazyflie cf;
  auto link = udp_link(cf);
  ASSERT_TRUE(link);
  const CrazyflieIdentity id = probe_protocol(*link, {.timeout_ns = 5000 * kMs});
  EXPECT_TRUE(id.crazyflie_banner);
  EXPECT_EQ(id.protocol_version, 12);
  EXPECT_EQ(id.firmware, "2026.04");
  EXPECT_EQ(id.device_type, "CF2.1");
}

TEST(LinkTools, RequestIsResentWithoutSafelinkUntilTheReplyComes) {
  UdpCrazyflie cf;
  cf.ignore_requests(2);  // two lost requests
  auto link = udp_link(cf);
  ASSERT_TRUE(link);
  ASSERT_FALSE(link->counters().safelink);
  const auto reply =
      request_reply(*link, crtp::encode_version_request(crtp::VersionCommand::kProtocol),
                    is_protocol_reply, {.timeout_ns = 5000 * kMs, .resend_period_ns = 20 * kMs});
  ASSERT_TRUE(reply);
  EXPECT_EQ(*crtp::decode_protocol_version(*reply), 12);
  EXPECT_GE(cf.requests(), 3);  // the third copy was answered
}

TEST(LinkTools, OtherDownlinkGoesToTheSinkAndSilenceTimesOut) {
  UdpCrazyflie cf;
  cf.console_before_answers("hello");
  auto link = udp_link(cf);
  ASSERT_TRUE(link);
  std::vector<std::string> console;
  const RequestOptions options{.timeout_ns = 5000 * kMs, .on_other = [&](const crtp::Packet& p) {
                                 if (auto text = crtp::decode_console(p)) {
                                   console.emplace_back(*text);
                                 }
                               }};
  EXPECT_TRUE(request_reply(*link, crtp::encode_version_request(crtp::VersionCommand::kProtocol),
                            is_protocol_reply, options));
  ASSERT_FALSE(console.empty());
  EXPECT_EQ(console.front(), "hello");
  // Nothing answers: no reply after the timeout, however often it was resent.
  cf.ignore_requests(1'000'000);
  const std::int64_t start_ns = fbpf::drivers::platform::now_ns();
  EXPECT_FALSE(request_reply(*link, crtp::encode_link_source(), crtp::is_crazyflie_source_reply,
                             {.timeout_ns = 100 * kMs, .resend_period_ns = 20 * kMs}));
  EXPECT_GE(fbpf::drivers::platform::now_ns() - start_ns, 100 * kMs);
  const CrazyflieIdentity id = probe_protocol(*link, {.timeout_ns = 50 * kMs});
  EXPECT_FALSE(id.crazyflie_banner);
  EXPECT_FALSE(id.protocol_version);
  EXPECT_FALSE(id.firmware);  // not asked once the protocol version did not come
  EXPECT_FALSE(id.device_type);
}

TEST(LinkTools, EchoRoundTripMatchesItsOwnPayload) {
  UdpCrazyflie cf;
  auto link = udp_link(cf);
  ASSERT_TRUE(link);
  for (std::uint32_t id = 0; id < 3; ++id) {
    const auto rtt = echo_round_trip(*link, id, {.timeout_ns = 5000 * kMs});
    ASSERT_TRUE(rtt) << id;
    EXPECT_GT(*rtt, 0);
  }
  cf.ignore_requests(1'000'000);
  EXPECT_FALSE(echo_round_trip(*link, 7, {.timeout_ns = 50 * kMs}));
}

class LinkToolsRadio : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!FakeCrazyradio::available()) {
      GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
    }
  }
};

TEST_F(LinkToolsRadio, ScanFindsTheVehicleOnItsChannelRateAndAddressOnly) {
  FakeCrazyradio fake({.bcd_device = 0x9955, .serial = "FBPF0009"});
  auto usb = UsbContext::create();
  ASSERT_TRUE(usb);
  auto scans = scan_radios(**usb, {.rates = {Datarate::k250K, Datarate::k1M, Datarate::k2M}});
  ASSERT_TRUE(scans) << scans.error().message;
  ASSERT_EQ(scans->size(), 1U);
  const DongleScan& s = scans->front();
  EXPECT_EQ(s.info.serial, "FBPF0009");
  EXPECT_TRUE(s.open_error.empty()) << s.open_error;
  ASSERT_EQ(s.found.size(), 1U);
  EXPECT_EQ(to_string(LinkUri{s.found.front()}), "radio://0/80/2M/E7E7E7E7E7");
  // Another address: nobody answers on any channel.
  auto other = scan_radios(**usb, {.address = 0xE7E7E7E701});
  ASSERT_TRUE(other);
  ASSERT_EQ(other->size(), 1U);
  EXPECT_TRUE(other->front().found.empty());
}

TEST_F(LinkToolsRadio, ProbeThroughTheDonglePollsForTheReplies) {
  FakeCrazyradio fake;
  RadioLinkOptions o;
  o.uri = std::get<RadioUri>(*parse_link_uri("radio://0/80/2M/E7E7E7E7E7"));
  o.timeouts.in_ms = 500;
  auto link = RadioLink::open(o, 0);
  ASSERT_TRUE(link) << link.error().message;
  const CrazyflieIdentity id = probe_protocol(**link, {.timeout_ns = 2000 * kMs});
  EXPECT_EQ(id.protocol_version, 12);
  EXPECT_EQ(id.firmware, "2026.04");
  EXPECT_FALSE(id.device_type);  // the fake does not answer the device type
}
