// The one device status shape: text cut to fit, never overflowing; describe() says everything.
#include "drivers/platform/device_status.hpp"

#include <string>
#include <type_traits>

#include <gtest/gtest.h>

namespace {

using fbpf::drivers::platform::DeviceKind;
using fbpf::drivers::platform::DeviceState;
using fbpf::drivers::platform::DeviceStatus;

TEST(DeviceStatus, IsPlainDataAnRtThreadCanPublish) {
  EXPECT_TRUE(std::is_trivially_copyable_v<DeviceStatus>);
}

TEST(DeviceStatus, CutsLongTextAndDescribesItself) {
  DeviceStatus s;
  s.kind = DeviceKind::kRadio;
  s.state = DeviceState::kLost;
  s.set_uri(std::string(500, 'u'));
  EXPECT_EQ(s.uri_text().size(), DeviceStatus::kTextBytes - 1);
  s.set_uri("radio://0/80/2M/E7E7E7E7E7");
  EXPECT_EQ(s.uri_text(), "radio://0/80/2M/E7E7E7E7E7");
  EXPECT_FALSE(s.has_error);
  s.counters = {.items = 12, .errors = 3, .drops = 2, .timeouts = 1, .reopens = 4};
  EXPECT_EQ(s.describe(),
            "radio radio://0/80/2M/E7E7E7E7E7: lost; 12 items, 3 errors, 2 drops, 1 timeouts, "
            "4 reopens");
  s.set_error(3, "disconnected");
  EXPECT_TRUE(s.has_error);
  EXPECT_EQ(s.error_code, 3);
  EXPECT_NE(s.describe().find("; last error 3: disconnected"), std::string::npos) << s.describe();
}

}  // namespace
