// core/common/units.hpp: the constants every module took from it are the ones they had.
#include "core/common/units.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace fbpf::core {
namespace {

TEST(Units, TimeConstants) {
  static_assert(kNsPerUs * 1000 == kNsPerMs && kNsPerMs * 1000 == kNsPerS);
  static_assert(kNsPerS == 1'000'000'000);
  static_assert(kNsPerSecond == 1e9);
  EXPECT_EQ(static_cast<double>(kNsPerS), kNsPerSecond);
}

TEST(Units, SecondsAndNanoseconds) {
  EXPECT_EQ(seconds_to_ns(1.5), 1'500'000'000);
  EXPECT_EQ(seconds_to_ns(0.0), 0);
  EXPECT_EQ(seconds_to_ns(-0.25), -250'000'000);
  EXPECT_EQ(seconds_to_ns(1e-10), 0) << "whole nanoseconds, truncated";
  EXPECT_EQ(ns_to_seconds(2'500'000'000), 2.5);
  // The same arithmetic as the `x * 1e9` and `x / 1e9` the modules wrote before, bit for bit.
  for (const double s : {0.1, 1.0 / 3.0, 12.345678901, 600.0}) {
    EXPECT_EQ(seconds_to_ns(s), static_cast<std::int64_t>(s * 1e9)) << s;
  }
  for (const std::int64_t ns : {std::int64_t{1}, std::int64_t{33'366'666}, kNsPerS * 3600}) {
    EXPECT_EQ(ns_to_seconds(ns), static_cast<double>(ns) / 1e9) << ns;
  }
}

TEST(Units, DegreesAndRadians) {
  // The definition the modules' own kDegToRad had (π / 180), bit for bit.
  EXPECT_EQ(kDegToRad, std::numbers::pi / 180.0);
  EXPECT_EQ(kRadToDeg, 180.0 / std::numbers::pi);
  EXPECT_DOUBLE_EQ(180.0 * kDegToRad, std::numbers::pi);
  EXPECT_DOUBLE_EQ(kRadToDeg * kDegToRad, 1.0);
  EXPECT_DOUBLE_EQ(std::sin(30.0 * kDegToRad), 0.5);
}

}  // namespace
}  // namespace fbpf::core
