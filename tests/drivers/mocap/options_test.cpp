// The mocap URI and the axis convention.
#include <cmath>

#include <gtest/gtest.h>

#include "drivers/mocap/natnet/axis.hpp"
#include "drivers/mocap/natnet/natnet_options.hpp"

namespace fbpf::drivers::mocap::natnet {
namespace {

TEST(NatNetUri, EveryKey) {
  NatNetOptions o;
  ASSERT_TRUE(apply_natnet_uri(
      "natnet://192.168.0.106:1600?local=192.168.0.100&multicast=239.1.2.3&unicast=1&body=RaceQuad"
      "&data_port=1611",
      o));
  EXPECT_EQ(o.server_ip, "192.168.0.106");
  EXPECT_EQ(o.command_port, 1600);
  EXPECT_EQ(o.local_ip, "192.168.0.100");
  EXPECT_EQ(o.multicast_group, "239.1.2.3");
  EXPECT_TRUE(o.unicast);
  EXPECT_EQ(o.body, "RaceQuad");
  EXPECT_EQ(o.data_port, 1611);
  EXPECT_TRUE(validate(o));
}

TEST(NatNetUri, Rejections) {
  NatNetOptions o;
  EXPECT_FALSE(apply_natnet_uri("udp://1.2.3.4", o));
  EXPECT_FALSE(apply_natnet_uri("natnet://motive_pc", o));
  EXPECT_FALSE(apply_natnet_uri("natnet://-motive.local", o));
  EXPECT_FALSE(apply_natnet_uri("natnet://motive..local", o));
  const auto bad_host = apply_natnet_uri("natnet://mo%20tive", o);
  ASSERT_FALSE(bad_host);
  EXPECT_NE(bad_host.error().message.find("IPv4 address or a host name"), std::string::npos)
      << bad_host.error().message;
  EXPECT_FALSE(apply_natnet_uri("natnet://1.2.3.4:0", o));
  EXPECT_FALSE(apply_natnet_uri("natnet://1.2.3.4?local=1.2.3", o));
  EXPECT_FALSE(apply_natnet_uri("natnet://1.2.3.4?multicast=10.0.0.1", o));
  EXPECT_FALSE(apply_natnet_uri("natnet://1.2.3.4?unicast=yes", o));
  const auto unknown = apply_natnet_uri("natnet://1.2.3.4?bdy=x", o);
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("bdy"), std::string::npos);
  NatNetOptions any;
  any.local_ip = "0.0.0.0";
  EXPECT_FALSE(validate(any)) << "joining on INADDR_ANY is refused";
}

// Motive's PC by name (issue 19, point 4): resolved when the client starts (udp.hpp).
TEST(NatNetUri, TheServerMayBeAHostName) {
  NatNetOptions o;
  ASSERT_TRUE(apply_natnet_uri("natnet://motive-pc.lab.local:1510?local=192.168.0.100", o));
  EXPECT_EQ(o.server_ip, "motive-pc.lab.local");
  EXPECT_TRUE(validate(o));
  EXPECT_TRUE(is_host_name("localhost"));
  EXPECT_TRUE(is_host_name("a" + std::string(62, 'b')));
  EXPECT_FALSE(is_host_name("a" + std::string(63, 'b'))) << "a label is at most 63 characters";
  EXPECT_FALSE(is_host_name(""));
  EXPECT_FALSE(is_host_name("host-"));
  EXPECT_FALSE(is_host_name("host.-x"));
  NatNetOptions bad;
  bad.server_ip = "not a host";
  EXPECT_FALSE(validate(bad));
}

TEST(NatNetUri, QueryIsPercentDecoded) {
  NatNetOptions o;
  ASSERT_TRUE(apply_natnet_uri("natnet://1.2.3.4?body=Rigid%20Body&local=127.0.0.%31", o));
  EXPECT_EQ(o.body, "Rigid Body");
  EXPECT_EQ(o.local_ip, "127.0.0.1");
  ASSERT_TRUE(apply_natnet_uri("natnet://1.2.3.4?body=Rigid+Body", o));
  EXPECT_EQ(o.body, "Rigid+Body") << "'+' is a plus sign (RFC 3986)";
  ASSERT_TRUE(apply_natnet_uri("natnet://1.2.3.4?body=", o));
  EXPECT_EQ(o.body, "") << "empty: the first rigid body";
}

TEST(NatNetUri, BadQueriesNameTheKey) {
  for (const char* uri : {"natnet://1.2.3.4?body=%G1", "natnet://1.2.3.4?body=Rigid%",
                          "natnet://1.2.3.4?body=a&body=b", "natnet://1.2.3.4?body"}) {
    NatNetOptions o;
    const auto r = apply_natnet_uri(uri, o);
    ASSERT_FALSE(r) << uri;
    EXPECT_NE(r.error().message.find("\"body\""), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.rfind("mocap URI: ", 0), 0U) << r.error().message;
    EXPECT_EQ(r.error().field, "uri");
  }
  NatNetOptions o;
  const auto unknown = apply_natnet_uri("natnet://1.2.3.4?b%6Fdi=x", o);
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("bodi: unknown key"), std::string::npos)
      << "named decoded: " << unknown.error().message;
}

TEST(NatNetAxis, YUpToZUpIsPlusNinetyAboutX) {
  double p[3];
  double q[4];
  // Motive's up (+Y) becomes +Z; Motive's +Z becomes −Y.
  to_world(UpAxis::kYUp, {0.0F, 1.0F, 0.0F}, {}, p, q);
  EXPECT_DOUBLE_EQ(p[2], 1.0);
  to_world(UpAxis::kYUp, {0.0F, 0.0F, 1.0F}, {}, p, q);
  EXPECT_DOUBLE_EQ(p[1], -1.0);
  EXPECT_DOUBLE_EQ(q[3], 1.0);
  // A yaw in Motive (about its up axis Y) is a yaw about Z in the world.
  const float s = std::sin(0.25F);
  const float c = std::cos(0.25F);
  to_world(UpAxis::kYUp, {}, {0.0F, s, 0.0F, c}, p, q);
  EXPECT_DOUBLE_EQ(q[0], 0.0);
  EXPECT_DOUBLE_EQ(q[1], 0.0);
  EXPECT_DOUBLE_EQ(q[2], s);
  EXPECT_DOUBLE_EQ(q[3], c);
  // The rotation keeps handedness: x × y = z holds for the mapped axes.
  double ex[3];
  double ey[3];
  double ez[3];
  to_world(UpAxis::kYUp, {1, 0, 0}, {}, ex, q);
  to_world(UpAxis::kYUp, {0, 1, 0}, {}, ey, q);
  to_world(UpAxis::kYUp, {0, 0, 1}, {}, ez, q);
  EXPECT_DOUBLE_EQ(ex[1] * ey[2] - ex[2] * ey[1], ez[0]);
  EXPECT_DOUBLE_EQ(ex[2] * ey[0] - ex[0] * ey[2], ez[1]);
  EXPECT_DOUBLE_EQ(ex[0] * ey[1] - ex[1] * ey[0], ez[2]);
  // Z-up passes through.
  to_world(UpAxis::kZUp, {1.0F, 2.0F, 3.0F}, {0.1F, 0.2F, 0.3F, 0.9F}, p, q);
  EXPECT_DOUBLE_EQ(p[1], 2.0);
  EXPECT_DOUBLE_EQ(q[2], static_cast<double>(0.3F));
}

}  // namespace
}  // namespace fbpf::drivers::mocap::natnet
