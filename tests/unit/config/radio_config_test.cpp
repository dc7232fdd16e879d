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
  EXPECT_EQ(shipped->radio.max_setpoint_age_ms, defaults.max_setpoint_age_ms);
  EXPECT_EQ(shipped->radio.telemetry, defaults.telemetry);
  EXPECT_EQ(shipped->radio.log_period_ms, defaults.log_period_ms);
  EXPECT_EQ(shipped->radio.estimator, defaults.estimator);
  EXPECT_EQ(shipped->radio.ext_pos_std_dev_m, defaults.ext_pos_std_dev_m);
  EXPECT_EQ(shipped->radio.ext_quat_std_dev_rad, defaults.ext_quat_std_dev_rad);
  const core::control::FailsafeParams failsafe;
  EXPECT_EQ(shipped->control.failsafe.battery_land, failsafe.battery_land);
  EXPECT_EQ(shipped->control.failsafe.min_takeoff_voltage_v, failsafe.min_takeoff_voltage_v);
  EXPECT_EQ(shipped->control.failsafe.battery_stale_ns, failsafe.battery_stale_ns);
  EXPECT_EQ(shipped->control.failsafe.link_lost_ns, failsafe.link_lost_ns);
}

TEST(RadioConfig, ReadsKeysIntoLinkOptions) {
  const auto c = parse_config(R"([radio]
uri = "udp://127.0.0.1:19851"
power = 1
arc = 10
ard_bytes = 0
in_timeout_ms = 20
poll_period_ms = 5
max_setpoint_age_ms = 40
telemetry = false
log_period_ms = 50
toc_cache_dir = "/var/cache/fbpf/toc"
estimator = -1
ext_pos_std_dev_m = 0.001
[control.failsafe]
battery_land = false
min_takeoff_voltage_v = 3.7
link_lost_ms = 300
)",
                              "r.toml");
  ASSERT_TRUE(c) << c.error().message;
  const auto o = drivers::radio::link_options(c->radio);
  EXPECT_EQ(o.power, 1);
  EXPECT_EQ(o.arc, 10);
  EXPECT_EQ(o.ard, 0x80);
  EXPECT_EQ(o.timeouts.in_ms, 20U);
  EXPECT_EQ(drivers::radio::worker_options(c->radio).poll_period_ns, 5'000'000);
  EXPECT_EQ(drivers::radio::worker_options(c->radio).max_setpoint_age_ns, 40'000'000);
  EXPECT_FALSE(c->radio.telemetry);
  EXPECT_EQ(c->radio.log_period_ms, 50);
  EXPECT_EQ(c->radio.toc_cache_dir, "/var/cache/fbpf/toc");
  EXPECT_EQ(c->radio.estimator, -1);
  EXPECT_EQ(c->radio.ext_pos_std_dev_m, 0.001);
  EXPECT_FALSE(c->control.failsafe.battery_land);
  EXPECT_EQ(c->control.failsafe.min_takeoff_voltage_v, 3.7);
  EXPECT_EQ(c->control.failsafe.link_lost_ns, 300'000'000);
}

TEST(RadioConfig, Errors) {
  using testing::expect_error_naming;
  expect_error_naming("[radio]\nuri = \"radio://0/200\"\n", "r.toml:2: radio.uri", "r.toml");
  expect_error_naming("[radio]\narc = 16\n", "r.toml:2: radio.arc", "r.toml");
  expect_error_naming("[radio]\nchannel = 3\n", "r.toml:2: radio.channel", "r.toml");
  expect_error_naming("[radio]\nmax_setpoint_age_ms = 0\n", "r.toml:2: radio.max_setpoint_age_ms",
                      "r.toml");
  expect_error_naming("[radio]\nestimator = 7\n", "r.toml:2: radio.estimator", "r.toml");
  expect_error_naming("[radio]\next_pos_std_dev_m = -1\n", "r.toml:2: radio.ext_pos_std_dev_m",
                      "r.toml");
  expect_error_naming("[control.failsafe]\nmin_takeoff_voltage_v = 9\n",
                      "control.failsafe.min_takeoff_voltage_v", "r.toml");
}

}  // namespace
}  // namespace fbpf::config
