// core/common/clock_source.hpp: no clock reads 0; a clock is called with its context.
#include "core/common/clock_source.hpp"

#include <gtest/gtest.h>

namespace fbpf::core {
namespace {

std::int64_t step_clock(void* context) {
  auto* t = static_cast<std::int64_t*>(context);
  *t += 7;
  return *t;
}

TEST(ClockSource, WithoutAClockEveryReadingIsZero) {
  const ClockSource none;
  EXPECT_EQ(none.now(), 0);
  EXPECT_EQ(none.now(), 0);
}

TEST(ClockSource, CallsTheFunctionWithItsContext) {
  std::int64_t t = 100;
  const ClockSource clock{.now_ns = &step_clock, .context = &t};
  EXPECT_EQ(clock.now(), 107);
  EXPECT_EQ(clock.now(), 114);
  EXPECT_EQ(t, 114);
}

}  // namespace
}  // namespace fbpf::core
