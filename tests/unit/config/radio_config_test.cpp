// The [radio] table: defaults, every key, range and URI errors with file:line:key.
#include <filesystem>

#include <gtest/gtest.h>

#include "daemon/common/config.hpp"
#include "tests/support/config_errors.hpp"

namespace fbpf::config {
namespace {

TEST(RadioConfig, DefaultsAndShippedFile) {
  const auto c = parse_config("", "empty.toml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->radio.uri, "radio://0/80/2M/E7E7E7E7E7");
  const auto shipped = load_config(std::filesystem::path(FBPF_SOURCE_DIR) / "config" / "fbpf.toml");
  ASSERT_TRUE(shipped) << shipped.error().message;
  const drivers::radio::RadioConfig defaults;
  EXPECT_EQ(shipped->radio.uri, defaults.uri);
  EXPECT_EQ(shipped->radio.in_timeout_ms, defaults.in_timeout_ms);
  EXPECT_EQ(shipped->radio.poll_period_ms, defaults.poll_period_ms);
  EXPECT_EQ(shipped->radio.max_resends, defaults.max_resends);
}

TEST(RadioConfig, ReadsKeysIntoLinkOptions) {
  const auto c = parse_config(R"([radio]
uri = "udp://127.0.0.1:19851"
power = 1
arc = 10
ard_bytes = 0
in_timeout_ms = 20
poll_period_ms = 5
)",
                              "r.toml");
  ASSERT_TRUE(c) << c.error().message;
  const auto o = drivers::radio::link_options(c->radio);
  EXPECT_EQ(o.power, 1);
  EXPECT_EQ(o.arc, 10);
  EXPECT_EQ(o.ard, 0x80);
  EXPECT_EQ(o.timeouts.in_ms, 20U);
  EXPECT_EQ(drivers::radio::worker_options(c->radio).poll_period_ns, 5'000'000);
}

TEST(RadioConfig, Errors) {
  using testing::expect_error_naming;
  expect_error_naming("[radio]\nuri = \"radio://0/200\"\n", "r.toml:2: radio.uri", "r.toml");
  expect_error_naming("[radio]\narc = 16\n", "r.toml:2: radio.arc", "r.toml");
  expect_error_naming("[radio]\nchannel = 3\n", "r.toml:2: radio.channel", "r.toml");
}

}  // namespace
}  // namespace fbpf::config
