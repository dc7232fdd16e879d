#include "core/sim/mocap.hpp"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace fbpf::core::sim {
namespace {

TEST(Mocap, SamplesArriveAfterTheLatency) {
  MocapModel mocap(
      {.rate_hz = 120.0, .latency_ns = 8'000'000, .position_sigma_m = 0.0, .yaw_sigma_rad = 0.0},
      1);
  QuadrotorState truth;
  truth.position_m = {1.0, 2.0, 0.5};
  MocapPose s;
  EXPECT_FALSE(mocap.latest(0, s));
  mocap.capture(0, truth);
  EXPECT_FALSE(mocap.latest(7'999'999, s));
  ASSERT_TRUE(mocap.latest(8'000'000, s));
  EXPECT_TRUE(s.tracking_valid && s.has_mid_exposure);
  EXPECT_EQ(s.t_mid_exposure_ns, 0);
  EXPECT_EQ(s.t_receive_ns, 8'000'000);
  EXPECT_EQ(s.p_world_m[0], 1.0);
  EXPECT_EQ(s.p_world_m[1], 2.0);
  EXPECT_EQ(s.p_world_m[2], 0.5);
  truth.position_m.x() = 1.5;
  mocap.capture(mocap.period_ns(), truth);
  ASSERT_TRUE(mocap.latest(mocap.period_ns() + 7'000'000, s));
  EXPECT_EQ(s.p_world_m[0], 1.0);  // the newer one is still in flight
  ASSERT_TRUE(mocap.latest(mocap.period_ns() + 8'000'000, s));
  EXPECT_EQ(s.p_world_m[0], 1.5);
}

TEST(Mocap, AttitudeIsTheTruthsQuaternion) {
  MocapModel mocap({.position_sigma_m = 0.0, .yaw_sigma_rad = 0.0}, 3);
  QuadrotorState truth;
  truth.roll_rad = 0.1;
  truth.pitch_rad = -0.2;
  truth.yaw_rad = 1.0;
  mocap.capture(0, truth);
  MocapPose s;
  ASSERT_TRUE(mocap.latest(100'000'000, s));
  const Eigen::Quaterniond q(s.q_world_body[3], s.q_world_body[0], s.q_world_body[1],
                             s.q_world_body[2]);
  EXPECT_TRUE(q.toRotationMatrix().isApprox(rotation_from_euler(0.1, -0.2, 1.0), 1e-12));
}

TEST(Mocap, NoiseHasItsSigma) {
  MocapModel mocap({.position_sigma_m = 0.001, .yaw_sigma_rad = 0.0}, 9);
  QuadrotorState truth;
  double sum2 = 0.0;
  constexpr int kN = 4000;
  for (int i = 0; i < kN; ++i) {
    mocap.capture(i * mocap.period_ns(), truth);
    MocapPose s;
    ASSERT_TRUE(mocap.latest(i * mocap.period_ns() + 100'000'000, s));
    sum2 += s.p_world_m[0] * s.p_world_m[0];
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
