// The controller's building blocks: sign conventions, PID, low-pass, goal law, command shaping,
// the inner loops' step responses against the plant, parameter validation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/control/command_shaper.hpp"
#include "core/control/goal_controller.hpp"
#include "core/control/hysteresis.hpp"
#include "core/control/inner_loops.hpp"
#include "core/control/low_pass.hpp"
#include "core/control/pid.hpp"
#include "core/control/setpoint.hpp"
#include "tests/unit/control/plant.hpp"
#include "tests/unit/control/rig.hpp"

namespace fbpf::core::control {
namespace {

using testing::Plant;

constexpr double kDt = 0.01;

InnerLoopInput hover_input(double yaw_rad = 0.0) {
  return {.velocity_sp_mps = Vec2::Zero(),
          .z_sp_m = 0.5,
          .vz_sp_mps = 0.0,
          .velocity_mps = Vec3::Zero(),
          .z_m = 0.5,
          .yaw_rad = yaw_rad,
          .yaw_sp_rad = yaw_rad,
          .dt_s = kDt};
}

// The acceleration the plant gets from a setpoint, after its attitude has settled.
Vec3 plant_acceleration(const Setpoint& sp) {
  Plant plant;
  plant.position_m = Vec3(0.0, 0.0, 1.0);
  plant.unlocked = true;
  for (int i = 0; i < 500; ++i) {
    plant.advance(sp, 1e-3);
    plant.velocity_mps = Vec3::Zero();  // keep drag out of it
    plant.position_m = Vec3(0.0, 0.0, 1.0);
  }
  const Vec3 before = plant.velocity_mps;
  plant.advance(sp, 1e-3);
  return (plant.velocity_mps - before) / 1e-3;
}

// ---- sign conventions (right-hand, core/control/setpoint.hpp; the wire signs are tested with
// their adapter in tests/unit/adapters) ----------------------------------------------------

Setpoint rpyt(const InnerLoopOutput& out) {
  Setpoint sp;
  sp.attitude = out.attitude;
  sp.thrust = out.thrust;
  return sp;
}

TEST(Signs, PositiveXVelocityErrorPitchesTowardsPlusX) {
  InnerLoops loops(ControlParams{});
  InnerLoopInput in = hover_input();
  in.velocity_sp_mps = Vec2(0.3, 0.0);
  const InnerLoopOutput out = loops.update(in);
  EXPECT_GT(out.attitude.pitch_rad, 0.0);  // nose down
  EXPECT_NEAR(out.attitude.roll_rad, 0.0, 1e-8);
  const Vec3 a = plant_acceleration(rpyt(out));
  EXPECT_GT(a.x(), 0.5);
  EXPECT_NEAR(a.y(), 0.0, 1e-9);
}

TEST(Signs, PositiveYVelocityErrorRollsLeftSideDown) {
  InnerLoops loops(ControlParams{});
  InnerLoopInput in = hover_input();
  in.velocity_sp_mps = Vec2(0.0, 0.3);
  const InnerLoopOutput out = loops.update(in);
  EXPECT_LT(out.attitude.roll_rad, 0.0);  // left side down
  EXPECT_GT(plant_acceleration(rpyt(out)).y(), 0.5);
}

TEST(Signs, YawEnters) {
  // At yaw 90° the body x axis is world +y: a +x world error needs the right side down.
  InnerLoops loops(ControlParams{});
  InnerLoopInput in = hover_input(std::numbers::pi / 2.0);
  in.velocity_sp_mps = Vec2(0.3, 0.0);
  const InnerLoopOutput out = loops.update(in);
  EXPECT_GT(out.attitude.roll_rad, 0.0);
  EXPECT_NEAR(out.attitude.pitch_rad, 0.0, 1e-6);
  const Setpoint sp = rpyt(out);
  Plant plant;
  const Vec3 a = [&] {
    Plant p;
    p.yaw_rad = std::numbers::pi / 2.0;
    p.position_m = Vec3(0.0, 0.0, 1.0);
    p.unlocked = true;
    for (int i = 0; i < 500; ++i) {
      p.advance(sp, 1e-3);
      p.velocity_mps = Vec3::Zero();
      p.position_m = Vec3(0.0, 0.0, 1.0);
      p.yaw_rad = std::numbers::pi / 2.0;
    }
    const Vec3 before = p.velocity_mps;
    p.advance(sp, 1e-3);
    return Vec3((p.velocity_mps - before) / 1e-3);
  }();
  EXPECT_GT(a.x(), 0.5);
  EXPECT_NEAR(a.y(), 0.0, 0.05);
}

TEST(Signs, YawHoldTurnsTowardsTheSetpoint) {
  InnerLoops loops(ControlParams{});
  InnerLoopInput in = hover_input(0.0);
  in.yaw_sp_rad = 0.2;  // setpoint counter-clockwise of the heading
  const InnerLoopOutput out = loops.update(in);
  EXPECT_GT(out.attitude.yaw_rate_rad_s, 0.0);
  // Wrapping: from 170° to −170° is +20°, not −340°.
  EXPECT_GT(yaw_hold_rate(VehicleParams{}, -170.0 * kDegToRad, 170.0 * kDegToRad), 0.0);
  EXPECT_NEAR(wrap_angle(3.0 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.5), -0.5, 1e-15);
}

TEST(Signs, AltitudeErrorRaisesThrustAndTiltCompensates) {
  InnerLoops loops(ControlParams{});
  const VehicleParams v;
  InnerLoopInput in = hover_input();
  EXPECT_EQ(loops.update(in).thrust, static_cast<std::uint16_t>(v.hover_thrust));
  InnerLoops up(ControlParams{});
  in.z_sp_m = 0.8;
  EXPECT_GT(up.update(in).thrust, v.hover_thrust);
  InnerLoops tilted(ControlParams{});
  in = hover_input();
  in.velocity_sp_mps = Vec2(1.0, 0.0);
  const InnerLoopOutput out = tilted.update(in);
  EXPECT_NEAR(out.thrust, v.hover_thrust / std::cos(out.attitude.pitch_rad), 1.0);
}

TEST(Signs, TiltAndThrustAreLimited) {
  ControlParams p;
  InnerLoops loops(p);
  InnerLoopInput in = hover_input();
  in.velocity_sp_mps = Vec2(50.0, 50.0);
  in.z_sp_m = 100.0;
  const InnerLoopOutput out = loops.update(in);
  const double tilt = std::acos(std::cos(out.attitude.roll_rad) * std::cos(out.attitude.pitch_rad));
  EXPECT_LE(tilt, p.vehicle.max_tilt_rad + 1e-9);
  EXPECT_LE(out.thrust, p.vehicle.thrust_max);
  InnerLoops down(p);
  in.z_sp_m = -100.0;
  EXPECT_GE(down.update(in).thrust, p.vehicle.thrust_min);
}

// ---- PID --------------------------------------------------------------------------------------

PidParams pid_params() {
  return {.kp = 2.0,
          .ki = 1.0,
          .kd = 0.5,
          .integral_limit = 0.5,
          .output_limit = 1.0,
          .derivative_cutoff_hz = 1000.0};
}

TEST(Pid, ProportionalIntegralDerivativeOnMeasurement) {
  Pid pid(pid_params());
  EXPECT_DOUBLE_EQ(pid.update(0.1, 0.0, kDt), 2.0 * 0.1 + 1.0 * 0.1 * kDt);
  // A setpoint step does not kick the D term: only the measurement's change does.
  Pid fresh(pid_params());
  fresh.update(0.0, 0.0, kDt);
  const double after_step = fresh.update(0.3, 0.0, kDt);
  EXPECT_NEAR(after_step, 2.0 * 0.3 + 0.3 * kDt, 1e-12);
  Pid moving(pid_params());
  moving.update(0.0, 0.0, kDt);
  const double u = moving.update(0.0, 0.01, kDt);  // measurement rising at 1 unit/s
  EXPECT_LT(u, 2.0 * -0.01);                       // D opposes the motion
  EXPECT_DOUBLE_EQ(moving.update_with_rate(0.0, 0.0, 0.4, 0.0), -0.5 * 0.4 + moving.integral());
}

TEST(Pid, AntiWindupAndLimits) {
  Pid pid(pid_params());
  // A long saturating error: the output clamps, the integral stops growing at saturation.
  for (int i = 0; i < 1000; ++i) {
    EXPECT_LE(pid.update(10.0, 0.0, kDt), 1.0);
  }
  EXPECT_TRUE(pid.saturated());
  EXPECT_LT(pid.integral(), 0.05);  // without anti-windup it would sit at the 0.5 clamp
  // Once the error reverses the output leaves saturation at once.
  EXPECT_LT(pid.update(-0.1, 0.0, kDt), 0.0);

  PidParams no_p = pid_params();
  no_p.kp = 0.0;
  no_p.output_limit = 10.0;
  Pid integrating(no_p);
  for (int i = 0; i < 10000; ++i) {
    integrating.update(1.0, 1.0 - 1.0, kDt);
  }
  EXPECT_DOUBLE_EQ(integrating.integral(), 0.5);  // integral clamp
  integrating.set_integral(-3.0);
  EXPECT_DOUBLE_EQ(integrating.integral(), -0.5);
  integrating.reset();
  EXPECT_DOUBLE_EQ(integrating.integral(), 0.0);
}

// ---- low-pass ---------------------------------------------------------------------------------

TEST(LowPass, StepResponseAtTheTimeConstant) {
  for (double dt : {0.001, 0.01, 1.0 / 30.0}) {
    LowPass<double> f(20.0, 0.0);
    f.reset(0.0);
    const double tau = 1.0 / (2.0 * std::numbers::pi * 20.0);
    const int n = static_cast<int>(std::lround(tau * 10.0 / dt));
    for (int i = 0; i < n; ++i) {
      f.update(1.0, tau * 10.0 / n);
    }
    EXPECT_NEAR(f.value(), 1.0 - std::exp(-10.0), 1e-9) << dt;
  }
  LowPass<double> first(5.0, 0.0);
  EXPECT_DOUBLE_EQ(first.update(3.0, 0.01), 3.0);  // unprimed: takes the first sample
  EXPECT_DOUBLE_EQ(low_pass_alpha(5.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(low_pass_alpha(0.0, 0.1), 1.0);
}

// ---- goal law ---------------------------------------------------------------------------------

TEST(GoalController, SaturatedProportionalWithSlowDownAndRadius) {
  const GoalParams p;
  const GoalVelocity far = goal_velocity(p, Vec2(0.0, 0.0), Vec2(3.0, 4.0));
  EXPECT_NEAR(far.v_mps.norm(), p.cruise_speed_mps, 1e-12);
  EXPECT_NEAR(far.v_mps.normalized().dot(Vec2(0.6, 0.8)), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(far.distance_m, 5.0);
  EXPECT_FALSE(far.reached);
  const GoalVelocity near = goal_velocity(p, Vec2(0.0, 0.0), Vec2(0.25, 0.0));
  EXPECT_NEAR(near.v_mps.x(), p.cruise_speed_mps * 0.25 / p.slowdown_radius_m, 1e-12);
  GoalParams floor = p;
  floor.min_speed_mps = 0.1;
  EXPECT_NEAR(goal_velocity(floor, Vec2(0.0, 0.0), Vec2(0.16, 0.0)).v_mps.x(), 0.1, 1e-12);
  const GoalVelocity in = goal_velocity(p, Vec2(0.0, 0.0), Vec2(0.1, 0.0));
  EXPECT_TRUE(in.reached);
  EXPECT_EQ(in.v_mps, Vec2::Zero());
  EXPECT_TRUE(goal_velocity(p, Vec2(1.0, 1.0), Vec2(1.0, 1.0)).reached);
}

// ---- command shaping --------------------------------------------------------------------------

// Features at image offsets from the optical centre (360, 240).
std::vector<pf::Feature> features_at(const std::vector<Vec2>& offsets) {
  std::vector<pf::Feature> out;
  out.reserve(offsets.size());
  for (const Vec2& o : offsets) {
    out.push_back({.p_px = Vec2(360.0, 240.0) + o, .inlier = true});
  }
  return out;
}

ShapingInput shaping_input(const Vec2& v_goal, std::span<const pf::Feature> features,
                           double yaw = 0.0) {
  return {.goal_velocity_mps = v_goal,
          .yaw_rad = yaw,
          .features = features,
          .inlier_count = features.size(),
          .goal_only = false,
          .velocity_mps = v_goal,
          .dt_s = kDt};
}

CommandShaper shaper(const ShapingParams& s = {}, double lambda = 0.45) {
  pf::FieldParams field;
  field.lambda = lambda;
  return CommandShaper::create(s, field, testing::test_camera()).value();
}

TEST(CommandShaper, NoFeaturesFliesTheGoalVelocity) {
  CommandShaper c = shaper();
  const ShapedCommand out = c.shape(shaping_input(Vec2(0.3, 0.0), {}));
  EXPECT_FALSE(out.feature_present);
  EXPECT_NEAR((out.v_mps - Vec2(0.3, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(c.shape(shaping_input(Vec2::Zero(), {})).v_mps, Vec2::Zero());
}

TEST(CommandShaper, FeaturesLeftOfTheGoalPullLeftThroughMountingAndYaw) {
  // Camera: image up (−v) is the nose (+x body), image left (−u) is +y body.
  // Goal along +x world at yaw 0; features in the image's upper left = ahead-left.
  const auto feats = features_at({Vec2(-150.0, -150.0), Vec2(-160.0, -140.0)});
  CommandShaper c = shaper();
  const ShapedCommand out = c.shape(shaping_input(Vec2(0.3, 0.0), feats));
  ASSERT_TRUE(out.feature_present);
  EXPECT_NEAR(out.feature_action.normalized().dot(Vec2(1.0, 1.0).normalized()), 1.0, 0.01);
  EXPECT_GT(out.v_mps.y(), 0.0);
  EXPECT_GT(out.v_mps.x(), 0.0);
  // λ·ĝ + (1−λ)·ã, scaled by |v_g|.
  const Vec2 expected = 0.3 * (0.45 * Vec2(1.0, 0.0) + 0.55 * out.feature_action);
  EXPECT_NEAR((out.v_mps - expected).norm(), 0.0, 1e-12);

  // The same scene at yaw 90°: the body x axis is world +y, so the goal (world +x) is body −y
  // (image right); features ahead-left of it in body terms are image up-right.
  const auto turned = features_at({Vec2(150.0, -150.0), Vec2(140.0, -160.0)});
  CommandShaper c90 = shaper();
  const ShapedCommand out90 =
      c90.shape(shaping_input(Vec2(0.3, 0.0), turned, std::numbers::pi / 2.0));
  ASSERT_TRUE(out90.feature_present);
  EXPECT_NEAR(out90.feature_action.normalized().dot(Vec2(1.0, 1.0).normalized()), 1.0, 0.01);
}

TEST(CommandShaper, FeatureActionIsLowPassedAt20Hz) {
  const auto left = features_at({Vec2(-200.0, 0.0)});    // body +y → world +y at yaw 0
  const auto right = features_at({Vec2(200.0, -10.0)});  // world −y (slightly ahead)
  CommandShaper c = shaper();
  ShapedCommand out = c.shape(shaping_input(Vec2(0.3, 0.0), left));
  EXPECT_NEAR(out.feature_action.y(), 1.0, 1e-9);
  out = c.shape(shaping_input(Vec2(0.3, 0.0), right));
  const double alpha = low_pass_alpha(20.0, kDt);
  EXPECT_NEAR(out.feature_action.y(), 1.0 + alpha * (-std::cos(0.05) - 1.0), 0.01);
  EXPECT_GT(out.feature_action.y(), -0.5);  // one step covers 1 − e^(−2π·20·0.01) of it
  for (int i = 0; i < 20; ++i) {
    out = c.shape(shaping_input(Vec2(0.3, 0.0), right));
  }
  EXPECT_LT(out.feature_action.y(), -0.99);
}

TEST(CommandShaper, EdgeStallAndLambdaAdaptationEscapesIt) {
  // All features behind the vehicle (the carpet it is leaving): v̄_f ≈ −ĝ, so with λ = 0.45
  // v̄ = (2λ − 1)ĝ points backwards (docs/experiment.md).
  // Behind = image down (+v); symmetric about the axis so that the sum points straight back.
  const auto behind = features_at({Vec2(100.0, 150.0), Vec2(-100.0, 150.0)});
  CommandShaper fixed = shaper();
  ShapingInput in = shaping_input(Vec2(0.3, 0.0), behind);
  in.inlier_count = 100;
  in.velocity_mps = Vec2::Zero();  // stalled
  ShapedCommand out;
  for (int i = 0; i < 100; ++i) {
    out = fixed.shape(in);
  }
  // θ ≈ 146° ≤ θ_cs = 165° (θ̂_cs = 30°): small attractive charges, their sum points to −ĝ.
  ASSERT_TRUE(out.feature_present);
  EXPECT_NEAR(out.blended.x(), 2.0 * 0.45 - 1.0, 1e-9);
  EXPECT_NEAR(out.blended.y(), 0.0, 1e-9);
  EXPECT_LT(out.v_mps.x(), 0.0);

  ShapingParams adaptive;
  adaptive.lambda_adapt.enabled = true;
  CommandShaper adapt = shaper(adaptive);
  bool forward = false;
  double max_lambda = 0.0;
  for (int i = 0; i < 1000; ++i) {
    out = adapt.shape(in);
    max_lambda = std::max(max_lambda, out.lambda);
    forward = forward || out.v_mps.x() > 0.0;
  }
  EXPECT_TRUE(forward);
  EXPECT_LE(max_lambda, adaptive.lambda_adapt.lambda_max + 1e-12);
  EXPECT_NEAR(out.lambda, adaptive.lambda_adapt.lambda_max, 1e-12);  // bounded
  // Progress resumes: λ relaxes back towards λ₀ at relax_rate.
  in.velocity_mps = Vec2(0.3, 0.0);
  for (int i = 0; i < 2000; ++i) {
    out = adapt.shape(in);
  }
  EXPECT_NEAR(out.lambda, 0.45, 1e-9);
  // Inliers thin out: λ falls to lambda_min (the features get more weight).
  in.inlier_count = 10;
  for (int i = 0; i < 1000; ++i) {
    out = adapt.shape(in);
  }
  EXPECT_NEAR(out.lambda, adaptive.lambda_adapt.lambda_min, 1e-12);
  adapt.reset();
  EXPECT_DOUBLE_EQ(adapt.lambda(), 0.45);
}

TEST(CommandShaper, GoalOnlyIsLambdaOne) {
  const auto left = features_at({Vec2(-200.0, 0.0)});
  CommandShaper c = shaper();
  ShapingInput in = shaping_input(Vec2(0.3, 0.0), left);
  in.goal_only = true;
  const ShapedCommand out = c.shape(in);
  EXPECT_DOUBLE_EQ(out.lambda, 1.0);
  EXPECT_NEAR((out.v_mps - Vec2(0.3, 0.0)).norm(), 0.0, 1e-12);
}

// ---- step responses against the plant ---------------------------------------------------------

struct StepResponse {
  double overshoot = 0.0;   // fraction of the step
  double settling_s = 0.0;  // last time outside the band
};

// Runs the inner loops against the plant from hover; `measure` reads the response.
template <class Setup, class Measure>
StepResponse step_response(double step, double band, double duration_s, Setup setup,
                           Measure measure) {
  const ControlParams params;
  InnerLoops loops(params);
  Plant plant;
  plant.position_m = Vec3(0.0, 0.0, 0.5);
  plant.unlocked = true;
  plant.thrust_n = params.vehicle.mass_kg * kGravityMps2;
  StepResponse r;
  const int steps = static_cast<int>(duration_s / kDt);
  for (int i = 0; i < steps; ++i) {
    InnerLoopInput in = hover_input();
    in.velocity_mps = plant.velocity_mps;
    in.z_m = plant.position_m.z();
    setup(in);
    const Setpoint sp = rpyt(loops.update(in));
    for (int k = 0; k < 10; ++k) {
      plant.advance(sp, 1e-3);
    }
    const double y = measure(plant);
    r.overshoot = std::max(r.overshoot, (y - step) / step);
    if (std::abs(y - step) > band * step) {
      r.settling_s = (i + 1) * kDt;
    }
  }
  return r;
}

// Records `r` as the test's properties, prints it (as `loop`), and checks it against the limits.
void expect_step_response(const char* loop, const StepResponse& r, double max_overshoot,
                          double max_settling_s) {
  ::testing::Test::RecordProperty("overshoot", std::to_string(r.overshoot));
  ::testing::Test::RecordProperty("settling_s", std::to_string(r.settling_s));
  std::printf("%s overshoot %.3f settling %.2f s\n", loop, r.overshoot, r.settling_s);
  EXPECT_LT(r.overshoot, max_overshoot);
  EXPECT_LT(r.settling_s, max_settling_s);
}

TEST(StepResponse, VelocityLoop) {
  const StepResponse r = step_response(
      0.3, 0.05, 6.0, [](InnerLoopInput& in) { in.velocity_sp_mps = Vec2(0.3, 0.0); },
      [](const Plant& p) { return p.velocity_mps.x(); });
  expect_step_response("velocity", r, 0.10, 1.0);
}

TEST(StepResponse, AltitudeLoop) {
  const StepResponse r = step_response(
      0.3, 0.05, 8.0, [](InnerLoopInput& in) { in.z_sp_m = 0.8; },
      [](const Plant& p) { return p.position_m.z() - 0.5; });
  expect_step_response("altitude", r, 0.10, 2.0);
}

TEST(StepResponse, AltitudeLoopLearnsAHeavierVehicle) {
  // The plant makes 10 % less thrust than the model: the integral (the hover correction)
  // takes up the difference and the height still settles.
  const ControlParams params;
  InnerLoops loops(params);
  testing::PlantParams pp;
  pp.thrust_scale = 0.9;
  Plant plant(pp);
  plant.position_m = Vec3(0.0, 0.0, 0.5);
  plant.unlocked = true;
  for (int i = 0; i < 1000; ++i) {
    InnerLoopInput in = hover_input();
    in.velocity_mps = plant.velocity_mps;
    in.z_m = plant.position_m.z();
    const Setpoint sp = rpyt(loops.update(in));
    for (int k = 0; k < 10; ++k) {
      plant.advance(sp, 1e-3);
    }
  }
  EXPECT_NEAR(plant.position_m.z(), 0.5, 0.01);
  EXPECT_NEAR(loops.hover_thrust(), params.vehicle.hover_thrust / 0.9, 300.0);
}

// ---- hysteresis -------------------------------------------------------------------------------

TEST(Hysteresis, RaisesAfterTheDelayAndClearsAfterTheHold) {
  Hysteresis h(100, 300);
  EXPECT_EQ(h.update(0, true, false), Transition::kNone);
  EXPECT_EQ(h.update(99, true, false), Transition::kNone);
  EXPECT_EQ(h.update(100, true, false), Transition::kRaised);
  EXPECT_EQ(h.update(150, false, false), Transition::kNone);  // between the bands: holds
  EXPECT_TRUE(h.active());
  EXPECT_EQ(h.update(200, false, true), Transition::kNone);
  EXPECT_EQ(h.update(400, true, false), Transition::kNone);  // relapse restarts the hold
  EXPECT_EQ(h.update(500, false, true), Transition::kNone);
  EXPECT_EQ(h.update(799, false, true), Transition::kNone);
  EXPECT_EQ(h.update(800, false, true), Transition::kCleared);
  Hysteresis forced(1000, 0);
  EXPECT_EQ(forced.update(0, true, false, true), Transition::kRaised);
}

// ---- parameters -------------------------------------------------------------------------------

TEST(ControlParams, DefaultsAreValidAndEveryRuleNamesItsKey) {
  EXPECT_TRUE(validate(ControlParams{}).has_value());
  struct Case {
    const char* field;  // the key the error names
    void (*spoil)(ControlParams&);
  };
  const Case cases[] = {
      {"vehicle.mass_kg", [](ControlParams& p) { p.vehicle.mass_kg = -1.0; }},
      {"vehicle.max_thrust_n",
       [](ControlParams& p) { p.vehicle.max_thrust_n = 0.2; }},  // cannot lift 32 g
      {"vehicle.hover_thrust", [](ControlParams& p) { p.vehicle.hover_thrust = 61000.0; }},
      {"velocity_pid.output_limit", [](ControlParams& p) { p.velocity_pid.output_limit = 0.0; }},
      {"vertical_velocity_pid.kp",
       [](ControlParams& p) { p.vertical_velocity_pid.kp = std::nan(""); }},
      {"altitude.max_speed_mps", [](ControlParams& p) { p.altitude.max_speed_mps = 0.0; }},
      {"goal.min_speed_mps", [](ControlParams& p) { p.goal.min_speed_mps = 1.0; }},
      {"lambda_adapt.lambda_min",
       [](ControlParams& p) { p.shaping.lambda_adapt.lambda_min = 0.9; }},
      {"failsafe.max_step_gap_ms",  // not well inside the 500 ms watchdog
       [](ControlParams& p) { p.failsafe.max_step_gap_ns = 300 * kNsPerMs; }},
      {"failsafe.recover_inliers", [](ControlParams& p) { p.failsafe.recover_inliers = 10; }},
      {"geofence.x_max_m", [](ControlParams& p) { p.geofence.x_max_m = p.geofence.x_min_m; }},
      {"flight.touchdown_height_m", [](ControlParams& p) { p.flight.touchdown_height_m = 1.0; }},
  };
  for (const Case& c : cases) {
    ControlParams p;
    c.spoil(p);
    const auto r = validate(p);
    ASSERT_FALSE(r.has_value()) << c.field;
    EXPECT_EQ(r.error().field, c.field);
  }
}

}  // namespace
}  // namespace fbpf::core::control
