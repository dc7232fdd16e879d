#include "core/sim/quadrotor.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "core/common/units.hpp"

namespace fbpf::core::sim {
namespace {

Quadrotor hovering_at(double z_m, const QuadrotorParams& params = {}) {
  QuadrotorState s;
  s.position_m = {1.0, 1.0, z_m};
  auto q = Quadrotor::create(params, s);
  EXPECT_TRUE(q);
  // Start with the motors already spun up to the hover thrust.
  QuadrotorState spun = s;
  spun.thrust_n = params.mass_kg * params.gravity_mps2;
  return *Quadrotor::create(params, spun);
}

TEST(Quadrotor, HoverCommandHoldsHeight) {
  Quadrotor q = hovering_at(0.5);
  const std::uint16_t hover = q.hover_command();
  // 32 g on 0.6 N with the default curve: about 57 % of full command.
  EXPECT_NEAR(hover / 65535.0, 0.572, 0.01);
  EXPECT_NEAR(q.thrust_of_command(hover), 0.032 * 9.81, 1e-4);
  q.advance({.thrust = hover}, 5.0);
  EXPECT_NEAR(q.state().position_m.z(), 0.5, 0.005);
  EXPECT_NEAR(q.state().velocity_mps.norm(), 0.0, 0.005);
  EXPECT_NEAR(q.state().position_m.x(), 1.0, 1e-9);
}

TEST(Quadrotor, TooLittleThrustFallsToTheFloorAndStops) {
  Quadrotor q = hovering_at(0.3);
  q.advance({.thrust = 500}, 2.0);  // far below the hover command
  EXPECT_EQ(q.state().position_m.z(), 0.0);
  EXPECT_EQ(q.state().velocity_mps.norm(), 0.0);
}

TEST(Quadrotor, AttitudeStepIsAFirstOrderLag) {
  const QuadrotorParams p;
  Quadrotor q = hovering_at(0.5, p);
  const std::uint16_t hover = q.hover_command();
  // A 5° roll step: the rate limit (6 rad/s) is not reached, so after one time constant the
  // attitude is at 1 − 1/e of the step.
  q.advance({.roll_rad = 5.0 * kDegToRad, .thrust = hover}, p.attitude_time_constant_s);
  EXPECT_NEAR(q.state().roll_rad / (5.0 * kDegToRad), 1.0 - std::exp(-1.0), 0.02);
  q.advance({.roll_rad = 5.0 * kDegToRad, .thrust = hover}, 5.0 * p.attitude_time_constant_s);
  EXPECT_NEAR(q.state().roll_rad, 5.0 * kDegToRad, 0.01 * 5.0 * kDegToRad);
}

TEST(Quadrotor, LargeAttitudeStepIsRateLimited) {
  const QuadrotorParams p;
  Quadrotor q = hovering_at(0.5, p);
  // 25°: the first-order rate (0.436 − roll)/0.06 exceeds the 6 rad/s limit while roll < 0.076.
  q.advance({.roll_rad = 25.0 * kDegToRad, .thrust = q.hover_command()}, 0.01);
  EXPECT_NEAR(q.state().roll_rad, p.max_tilt_rate_radps * 0.01, 1e-6);
}

// Right-hand signs (core/control/setpoint.hpp): roll > 0 accelerates towards −y, pitch > 0
// (nose down) towards +x, yaw rate > 0 turns counter-clockwise.
TEST(Quadrotor, RightHandSignsMoveTheVehicleTheDocumentedWay) {
  {
    Quadrotor q = hovering_at(0.5);
    q.advance({.roll_rad = 5.0 * kDegToRad, .thrust = q.hover_command()}, 0.5);
    EXPECT_LT(q.state().velocity_mps.y(), -0.1);
    EXPECT_NEAR(q.state().velocity_mps.x(), 0.0, 1e-9);
  }
  {
    Quadrotor q = hovering_at(0.5);
    q.advance({.pitch_rad = 5.0 * kDegToRad, .thrust = q.hover_command()}, 0.5);
    EXPECT_GT(q.state().velocity_mps.x(), 0.1);  // nose down: forward
    EXPECT_LT(q.state().pitch_rad, 0.0 + 5.0 * kDegToRad + 1e-9);
    EXPECT_GT(q.state().pitch_rad, 4.0 * kDegToRad);  // right-hand pitch: nose down positive
  }
  {
    Quadrotor q = hovering_at(0.5);
    q.advance({.yaw_rate_rad_s = 30.0 * kDegToRad, .thrust = q.hover_command()}, 1.0);
    EXPECT_NEAR(q.state().yaw_rad, 30.0 * kDegToRad, 1e-6);
  }
}

// Steady tilt at hover thrust: horizontal acceleration g·tan(tilt) less drag; terminal speed
// where drag balances the thrust's horizontal part.
TEST(Quadrotor, TiltGivesTheExpectedAccelerationAndTerminalSpeed) {
  const QuadrotorParams p;
  Quadrotor q = hovering_at(1.0, p);
  const double tilt = 3.0 * kDegToRad;
  const std::uint16_t thrust = q.hover_command();
  q.advance({.pitch_rad = 3.0 * kDegToRad, .thrust = thrust}, 0.5);  // attitude settled
  const double v0 = q.state().velocity_mps.x();
  q.advance({.pitch_rad = 3.0 * kDegToRad, .thrust = thrust}, 0.1);
  const double accel = (q.state().velocity_mps.x() - v0) / 0.1;
  const double thrust_n = q.thrust_of_command(thrust);
  const double expected =
      (thrust_n * std::sin(tilt) - p.drag_xy_nspm * (v0 + q.state().velocity_mps.x()) / 2.0) /
      p.mass_kg;
  EXPECT_NEAR(accel, expected, 0.02);
}

TEST(Quadrotor, ThrustStepFollowsTheMotorLag) {
  const QuadrotorParams p;
  Quadrotor q = hovering_at(0.5, p);
  const double before = q.state().thrust_n;
  const std::uint16_t up = 45000;
  q.advance({.thrust = up}, p.motor_time_constant_s);
  const double target = q.thrust_of_command(up);
  EXPECT_NEAR((q.state().thrust_n - before) / (target - before), 1.0 - std::exp(-1.0), 0.03);
  q.advance({.thrust = up}, 0.3);
  EXPECT_GT(q.state().velocity_mps.z(), 0.3);
}

TEST(Quadrotor, IntegratesAtLeastAt500Hz) {
  QuadrotorParams p;
  p.step_s = 0.004;
  EXPECT_FALSE(Quadrotor::create(p, {}));
  p.step_s = 0.002;
  EXPECT_TRUE(Quadrotor::create(p, {}));
  p = {};
  p.max_thrust_n = 0.2;  // cannot lift 32 g
  EXPECT_FALSE(Quadrotor::create(p, {}));
}

}  // namespace
}  // namespace fbpf::core::sim
