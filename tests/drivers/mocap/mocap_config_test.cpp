// The [mocap] configuration table: defaults, every key, and errors naming the key.
#include <gtest/gtest.h>

#include "daemon/common/config.hpp"

namespace fbpf::config {
namespace {

using drivers::mocap::natnet::UpAxis;

TEST(MocapConfig, DefaultFileParses) {
  auto config = load_config(FBPF_SOURCE_DIR "/config/fbpf.toml");
  ASSERT_TRUE(config) << config.error().message;
  EXPECT_EQ(config->mocap.server_ip, "127.0.0.1");
  EXPECT_EQ(config->mocap.local_ip, "127.0.0.1");
  EXPECT_EQ(config->mocap.up_axis, UpAxis::kYUp);
  EXPECT_FALSE(config->mocap.forced_version.known());
  EXPECT_EQ(config->mocap.keepalive_period_ns, 1'000'000'000);
}

TEST(MocapConfig, EveryKey) {
  auto config = parse_config(R"([mocap]
uri = "natnet://10.0.0.2?local=10.0.0.5&unicast=1&body=Crazyflie"
natnet_version = "4.1"
up_axis = "z"
server_info_timeout_ms = 200
server_info_attempts = 2
keepalive_period_ms = 500
echo_period_ms = 0
malformed_log_interval_ms = 5000
receive_buffer_bytes = 131072
max_rigid_bodies = 8
max_markers = 64
max_model_rigid_bodies = 16
)",
                             "<test>");
  ASSERT_TRUE(config) << config.error().message;
  const auto& m = config->mocap;
  EXPECT_EQ(m.server_ip, "10.0.0.2");
  EXPECT_EQ(m.local_ip, "10.0.0.5");
  EXPECT_TRUE(m.unicast);
  EXPECT_EQ(m.body, "Crazyflie");
  EXPECT_EQ(m.forced_version, (core::proto::natnet::Version{4, 1, 0, 0}));
  EXPECT_EQ(m.up_axis, UpAxis::kZUp);
  EXPECT_EQ(m.server_info_timeout_ns, 200'000'000);
  EXPECT_EQ(m.server_info_attempts, 2);
  EXPECT_EQ(m.keepalive_period_ns, 500'000'000);
  EXPECT_EQ(m.echo_period_ns, 0);
  EXPECT_EQ(m.malformed_log_interval_ns, 5'000'000'000);
  EXPECT_EQ(m.receive_buffer_bytes, 131072);
  EXPECT_EQ(m.capacity.rigid_bodies, 8U);
  EXPECT_EQ(m.capacity.markers, 64U);
  EXPECT_EQ(m.model_capacity.rigid_bodies, 16U);
}

TEST(MocapConfig, ErrorsNameTheKeyAndLine) {
  const struct {
    const char* text;
    const char* key;
  } cases[] = {
      {"[mocap]\nuri = \"udp://1.2.3.4\"\n", "uri"},
      {"[mocap]\nuri = \"natnet://1.2.3.4?local=0.0.0.0\"\n", "uri"},
      {"[mocap]\nnatnet_version = \"four\"\n", "natnet_version"},
      {"[mocap]\nup_axis = \"x\"\n", "up_axis"},
      {"[mocap]\nkeepalive_period_ms = 0\n", "keepalive_period_ms"},
      {"[mocap]\nmax_rigid_bodies = 0\n", "max_rigid_bodies"},
      {"[mocap]\nbody = \"x\"\n", "body"},
  };
  for (const auto& c : cases) {
    auto config = parse_config(c.text, "fbpf.toml");
    ASSERT_FALSE(config) << c.text;
    EXPECT_NE(config.error().message.find(c.key), std::string::npos)
        << c.text << " → " << config.error().message;
    EXPECT_NE(config.error().message.find("fbpf.toml:2"), std::string::npos)
        << config.error().message;
  }
}

}  // namespace
}  // namespace fbpf::config
