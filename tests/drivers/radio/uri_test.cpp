#include "drivers/radio/uri.hpp"

#include <gtest/gtest.h>

using namespace fbpf::drivers::radio;

namespace {
// The URI is refused with a message that starts with it and says `says`.
void expect_refused(const char* uri, const char* says) {
  const auto e = parse_link_uri(uri);
  ASSERT_FALSE(e) << uri;
  EXPECT_NE(e.error().message.find(says), std::string::npos) << e.error().message;
  EXPECT_EQ(e.error().message.rfind(uri, 0), 0U) << "the URI first: " << e.error().message;
}
}  // namespace

TEST(LinkUri, RadioForms) {
  auto full = parse_link_uri("radio://0/80/2M/E7E7E7E7E7");
  ASSERT_TRUE(full) << full.error().message;
  const auto& r = std::get<RadioUri>(*full);
  EXPECT_EQ(r.dongle_index, 0);
  EXPECT_EQ(r.channel, 80);
  EXPECT_EQ(r.datarate, Datarate::k2M);
  EXPECT_EQ(r.address, 0xE7E7E7E7E7U);
  EXPECT_TRUE(r.safelink);
  EXPECT_EQ(to_string(*full), "radio://0/80/2M/E7E7E7E7E7");

  auto short_form = parse_link_uri("radio://1/10/250K?safelink=0");
  ASSERT_TRUE(short_form);
  EXPECT_EQ(std::get<RadioUri>(*short_form).datarate, Datarate::k250K);
  EXPECT_FALSE(std::get<RadioUri>(*short_form).safelink);
  EXPECT_EQ(std::get<RadioUri>(*short_form).address, kDefaultAddress);

  auto serial = parse_link_uri("radio://FBPF0001/125/1M/0102030405");
  ASSERT_TRUE(serial);
  EXPECT_EQ(std::get<RadioUri>(*serial).dongle_serial, "FBPF0001");
  EXPECT_EQ(std::get<RadioUri>(*serial).address, 0x0102030405U);
}

TEST(LinkUri, RadioErrors) {
  for (const char* bad :
       {"radio://", "radio://0/126", "radio://0/80/3M", "radio://0/80/2M/E7E7E7E7E7E7",
        "radio://0/80/2M/E7E7E7E7EG", "radio://0/80/2M/E7E7E7E7E7?safelink=2", "radio://-1/80",
        "radio://0/80/2M/E7E7E7E7E7/x", "radio://0/80/2M/", "radio:///80", "serial://x"}) {
    EXPECT_FALSE(parse_link_uri(bad)) << bad;
  }
}

TEST(LinkUri, RadioQueryIsPercentDecodedAndChecked) {
  auto decoded = parse_link_uri("radio://0/80/2M?safelink=%30");
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_FALSE(std::get<RadioUri>(*decoded).safelink);
  auto trailing = parse_link_uri("radio://0/80/2M?safelink=0&");
  ASSERT_TRUE(trailing) << "an empty piece is skipped: " << trailing.error().message;
  EXPECT_FALSE(std::get<RadioUri>(*trailing).safelink);

  const auto unknown = parse_link_uri("radio://0/80/2M?safe=0");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("unknown option \"safe\""), std::string::npos)
      << unknown.error().message;
  const auto value = parse_link_uri("radio://0/80/2M?safelink=2");
  ASSERT_FALSE(value);
  EXPECT_NE(value.error().message.find("safelink: expected 0 or 1, got \"2\""), std::string::npos)
      << value.error().message;
  for (const char* bad : {"radio://0/80/2M?safelink=%3", "radio://0/80/2M?safelink=0&safelink=1",
                          "radio://0/80/2M?safelink"}) {
    const auto r = parse_link_uri(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find("\"safelink"), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.rfind(bad, 0), 0U) << "the URI first: " << r.error().message;
  }
}

TEST(LinkUri, Udp) {
  auto u = parse_link_uri("udp://127.0.0.1");
  ASSERT_TRUE(u);
  EXPECT_EQ(std::get<UdpUri>(*u).port, 19850);
  auto p = parse_link_uri("udp://localhost:19851");
  ASSERT_TRUE(p);
  EXPECT_EQ(std::get<UdpUri>(*p).host, "localhost");
  EXPECT_EQ(std::get<UdpUri>(*p).port, 19851);
  EXPECT_FALSE(parse_link_uri("udp://"));
  EXPECT_FALSE(parse_link_uri("udp://host:0"));
  EXPECT_FALSE(parse_link_uri("udp://host:70000"));
  EXPECT_FALSE(parse_link_uri("udp://:19850"));
  EXPECT_FALSE(std::get<UdpUri>(*p).handshake) << "the current cflib convention by default";
}

// CrazySim's older Gazebo plugin wants a handshake: `?handshake=1`.
TEST(LinkUri, UdpHandshakeForTheOlderGazeboPlugin) {
  auto h = parse_link_uri("udp://127.0.0.1:19850?handshake=1");
  ASSERT_TRUE(h) << h.error().message;
  EXPECT_TRUE(std::get<UdpUri>(*h).handshake);
  EXPECT_EQ(std::get<UdpUri>(*h).port, 19850);
  EXPECT_EQ(to_string(*h), "udp://127.0.0.1:19850?handshake=1");
  expect_refused("udp://127.0.0.1:19850?handshake=yes", "handshake: expected 0 or 1");
  expect_refused("udp://127.0.0.1:19850?safelink=0", "unknown option \"safelink\"");
}

// The forms crazyflie-link-cpp (Crazyswarm2) and cflib write: `*` for any dongle, `radio://0`
// alone, either case for the rate and the address, short addresses zero-padded.
TEST(LinkUri, RadioFormsOfTheEcosystem) {
  auto any = parse_link_uri("radio://*/80/2M/E7E7E7E7E7");
  ASSERT_TRUE(any) << any.error().message;
  EXPECT_EQ(std::get<RadioUri>(*any).dongle_index, kAnyDongle);
  EXPECT_TRUE(std::get<RadioUri>(*any).dongle_serial.empty()) << "`*` is not a serial";
  EXPECT_EQ(to_string(*any), "radio://*/80/2M/E7E7E7E7E7");

  auto bare = parse_link_uri("radio://0");
  ASSERT_TRUE(bare) << bare.error().message;
  EXPECT_EQ(std::get<RadioUri>(*bare).channel, kDefaultChannel) << "cflib's channel 2";
  EXPECT_EQ(std::get<RadioUri>(*bare).datarate, Datarate::k2M);
  EXPECT_EQ(std::get<RadioUri>(*bare).address, kDefaultAddress);

  auto lower = parse_link_uri("radio://0/80/2m/e7e7e7e7e7");
  ASSERT_TRUE(lower) << lower.error().message;
  EXPECT_EQ(std::get<RadioUri>(*lower).datarate, Datarate::k2M);
  EXPECT_EQ(std::get<RadioUri>(*lower).address, 0xE7E7E7E7E7U);
  EXPECT_EQ(std::get<RadioUri>(*parse_link_uri("radio://0/80/250k")).datarate, Datarate::k250K);
  EXPECT_EQ(std::get<RadioUri>(*parse_link_uri("radio://0/80/1m")).datarate, Datarate::k1M);

  auto short_address = parse_link_uri("radio://0/80/2M/E7");
  ASSERT_TRUE(short_address) << short_address.error().message;
  EXPECT_EQ(std::get<RadioUri>(*short_address).address, 0xE7U);
  EXPECT_EQ(to_string(*short_address), "radio://0/80/2M/00000000E7");

  auto serial = parse_link_uri("radio://fbpf0001/80");
  ASSERT_TRUE(serial);
  EXPECT_EQ(std::get<RadioUri>(*serial).dongle_serial, "FBPF0001") << "compared upper-case";
}

// link-cpp's and cflib's query keys: each works or is refused with a message naming it.
TEST(LinkUri, RadioQueryKeysOfTheEcosystem) {
  auto keys =
      parse_link_uri("radio://*/80/2M/E7E7E7E7E7?safelink=0&autoping=0&ackfilter=1&broadcast=0");
  ASSERT_TRUE(keys) << keys.error().message;
  const auto& r = std::get<RadioUri>(*keys);
  EXPECT_FALSE(r.safelink);
  EXPECT_FALSE(r.autoping);
  EXPECT_EQ(to_string(*keys), "radio://*/80/2M/E7E7E7E7E7?safelink=0&autoping=0");
  EXPECT_TRUE(std::get<RadioUri>(*parse_link_uri("radio://0/80")).autoping) << "on by default";

  expect_refused("radio://0/80/2M/E7E7E7E7E7?ackfilter=0", "ackfilter=0 is not supported");
  expect_refused("radio://0/80/2M/E7E7E7E7E7?broadcast=1", "broadcast=1 is not supported");
  expect_refused("radio://0/80/2M/E7E7E7E7E7?rate_limit=100", "rate_limit is not supported");
  expect_refused("radio://0/80/2M/E7E7E7E7E7?autoping=yes", "autoping: expected 0 or 1");
  expect_refused("radio://*/80/2M/*", "address \"*\"");
  expect_refused("usb://0", "USB cable is not supported");
}
