#include "core/sim/mocap.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace fbpf::core::sim {
namespace {

TEST(Mocap, SamplesArriveAfterTheLatency) {
  MocapModel mocap(
      {.rate_hz = 120.0, .latency_ns = 8'000'000, .position_sigma_m = 0.0, .yaw_sigma_rad = 0.0},
      1);
  QuadrotorState truth;
  truth.position_m = {1.0, 2.0, 0.5};
  MocapSample s;
  EXPECT_FALSE(mocap.latest(0, s));
  mocap.capture(0, truth);
  EXPECT_FALSE(mocap.latest(7'999'999, s));
  ASSERT_TRUE(mocap.latest(8'000'000, s));
  EXPECT_EQ(s.capture_t_ns, 0);
  EXPECT_EQ(s.position_m, truth.position_m);
  truth.position_m.x() = 1.5;
  mocap.capture(mocap.period_ns(), truth);
  ASSERT_TRUE(mocap.latest(mocap.period_ns() + 7'000'000, s));
  EXPECT_EQ(s.position_m.x(), 1.0);  // the newer one is still in flight
  ASSERT_TRUE(mocap.latest(mocap.period_ns() + 8'000'000, s));
  EXPECT_EQ(s.position_m.x(), 1.5);
}

TEST(Mocap, NoiseHasItsSigma) {
  MocapModel mocap({.position_sigma_m = 0.001, .yaw_sigma_rad = 0.0}, 9);
  QuadrotorState truth;
  double sum2 = 0.0;
  constexpr int kN = 4000;
  for (int i = 0; i < kN; ++i) {
    mocap.capture(i * mocap.period_ns(), truth);
    MocapSample s;
    ASSERT_TRUE(mocap.latest(i * mocap.period_ns() + 100'000'000, s));
    sum2 += s.position_m.x() * s.position_m.x();
  }
  EXPECT_NEAR(std::sqrt(sum2 / kN), 0.001, 0.00005);
}

TEST(Mocap, ValidatesOptions) {
  EXPECT_FALSE(validate(MocapOptions{.rate_hz = 0.0}));
  EXPECT_FALSE(validate(MocapOptions{.latency_ns = -1}));
  EXPECT_TRUE(validate(MocapOptions{}));
}

}  // namespace
}  // namespace fbpf::core::sim
