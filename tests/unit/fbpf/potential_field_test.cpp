#include "core/fbpf/potential_field.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace fbpf::core::pf {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

PotentialField make(const FieldParams& p = {}) {
  return PotentialField::create(p).value();
}

FieldParams fig3() {
  return {.lambda = 0.1, .theta_cs_hat_rad = 10.0 * kDegToRad, .r_px = 50.0, .s_px = 150.0};
}

// ---- eq. (4): charges ---------------------------------------------------------------------

TEST(Charge, HandComputedBranches) {
  const double theta_cs = kPi - (30.0 * kDegToRad) / 2.0;  // 165°
  EXPECT_DOUBLE_EQ(attractive_charge(0.0, theta_cs), 1.0);
  EXPECT_NEAR(attractive_charge(kPi / 2.0, theta_cs), 1.0 - 90.0 / 165.0, kTol);
  EXPECT_EQ(attractive_charge(theta_cs, theta_cs), 0.0);  // θ = θ_cs gives exactly 0
  EXPECT_EQ(attractive_charge(170.0 * kDegToRad, theta_cs), 0.0);
  EXPECT_EQ(attractive_charge(kPi, theta_cs), 0.0);
}

TEST(Charge, ThetaCsFromCentralAngle) {
  FieldParams p;
  p.theta_cs_hat_rad = 10.0 * kDegToRad;
  EXPECT_NEAR(theta_cs_rad(p), 175.0 * kDegToRad, kTol);
  EXPECT_NEAR(make(p).theta_cs(), 175.0 * kDegToRad, kTol);
}

// ---- eqs. (5)-(7): forces -------------------------------------------------------------------

TEST(Force, DeadZoneRampAndBeyond) {
  const double r = 50.0;
  const double s = 150.0;
  EXPECT_EQ(charge_force({30.0, 39.9}, 1.0, r, s), Vec2::Zero());   // d just under r
  EXPECT_EQ(charge_force({0.0, 49.999}, 1.0, r, s), Vec2::Zero());  // d < r
  const Vec2 ramp = charge_force({0.0, 125.0}, 0.5, r, s);          // d = 125: (75/150)·0.5
  EXPECT_NEAR(ramp.x(), 0.0, kTol);
  EXPECT_NEAR(ramp.y(), 0.25, kTol);
  const Vec2 beyond = charge_force({-300.0, 400.0}, 0.8, r, s);  // d = 500 > r + s
  EXPECT_NEAR(beyond.x(), -0.6 * 0.8, kTol);
  EXPECT_NEAR(beyond.y(), 0.8 * 0.8, kTol);
}

TEST(Force, PointsTowardsTheFeatureNotSwappedAxes) {
  // A feature to the right of p_c (û > 0, v̂ = 0) attracts to the right. The paper's
  // atan2(û, v̂) would give φ = 90° and a force along +v: docs/design.md §4 item 3.
  const Vec2 f = charge_force({300.0, 0.0}, 1.0, 50.0, 150.0);
  EXPECT_NEAR(f.x(), 1.0, kTol);
  EXPECT_NEAR(f.y(), 0.0, kTol);
}

TEST(Force, ContinuousAtRAndRPlusS) {
  const double r = 50.0;
  const double s = 150.0;
  const double eps = 1e-9;
  EXPECT_NEAR(charge_force({r + eps, 0.0}, 1.0, r, s).norm(), 0.0, 1e-8);
  EXPECT_NEAR(charge_force({r - eps, 0.0}, 1.0, r, s).norm(), 0.0, 1e-8);
  EXPECT_NEAR(charge_force({r + s - eps, 0.0}, 1.0, r, s).norm(),
              charge_force({r + s + eps, 0.0}, 1.0, r, s).norm(), 1e-8);
  EXPECT_NEAR(charge_force({r + s, 0.0}, 1.0, r, s).norm(), 1.0, kTol);
}

TEST(Force, FeatureAtPcWithZeroRadiusIsZero) {
  EXPECT_EQ(charge_force(Vec2::Zero(), 1.0, 0.0, 150.0), Vec2::Zero());
}

// ---- eqs. (9)-(11): total force, v̄_f, blend --------------------------------------------

TEST(Field, SingleFeatureHandComputed) {
  // p_c = (360, 240); feature at (360 + 100, 240): d = 100, θ = 0 for a goal along +u → q = 1,
  // ramp = (100 − 50)/150 = 1/3; f = (1/3, 0); v̄_f = (1, 0); v̄ = λ(1,0) + (1−λ)(1,0).
  const auto field = make();
  const std::vector<Feature> features = {{{460.0, 240.0}, true}};
  std::vector<Charge> charges(1);
  const auto r = field.evaluate(features, {2.0, 0.0}, {360.0, 240.0}, charges);
  ASSERT_EQ(r.charged, 1U);
  EXPECT_NEAR(charges[0].theta_rad, 0.0, kTol);
  EXPECT_NEAR(charges[0].q, 1.0, kTol);
  EXPECT_NEAR(charges[0].d_px, 100.0, kTol);
  EXPECT_NEAR(r.force.x(), 1.0 / 3.0, kTol);
  EXPECT_NEAR(r.force.y(), 0.0, kTol);
  ASSERT_TRUE(r.v_f.has_value());
  EXPECT_NEAR(r.v.x(), 1.0, kTol);
  EXPECT_NEAR(r.goal_image.x(), 1.0, kTol);
}

TEST(Field, PerpendicularFeatureBlend) {
  // Goal along +u, a feature straight down (+v) at d = 400: θ = 90°, q = 1 − 90/165.
  const auto field = make();
  const std::vector<Feature> features = {{{0.0, 400.0}, true}};
  const auto r = field.evaluate(features, {1.0, 0.0}, {0.0, 0.0});
  const double q = 1.0 - 90.0 / 165.0;
  EXPECT_NEAR(r.force.y(), q, kTol);
  EXPECT_NEAR(r.force.x(), 0.0, kTol);
  EXPECT_NEAR(r.v.x(), 0.45, kTol);
  EXPECT_NEAR(r.v.y(), 0.55, kTol);
}

TEST(Field, NoFeaturesGivesGoalAlone) {
  const auto field = make();
  const auto r = field.evaluate({}, {0.0, -3.0}, {360.0, 240.0});
  EXPECT_FALSE(r.v_f.has_value());
  EXPECT_EQ(r.force, Vec2::Zero());
  EXPECT_NEAR(r.v.y(), -1.0, kTol);
  EXPECT_EQ(r.charged, 0U);
}

TEST(Field, AllNeutralGivesGoalAlone) {
  // Features straight behind (θ = 180° > θ_cs = 165°) are neutral: |f| = 0.
  const auto field = make();
  const std::vector<Feature> features = {{{-400.0, 0.0}, true}, {{-300.0, 1.0}, true}};
  const auto r = field.evaluate(features, {1.0, 0.0}, {0.0, 0.0});
  EXPECT_EQ(r.charged, 2U);
  EXPECT_FALSE(r.v_f.has_value());
  EXPECT_NEAR(r.v.x(), 1.0, kTol);
}

TEST(Field, CancellingForcesGiveGoalAlone) {
  // Two features mirrored about the goal axis, both at θ = 90°: their forces cancel exactly.
  const auto field = make();
  const std::vector<Feature> features = {{{0.0, 400.0}, true}, {{0.0, -400.0}, true}};
  const auto r = field.evaluate(features, {1.0, 0.0}, {0.0, 0.0});
  EXPECT_EQ(r.force, Vec2::Zero());
  EXPECT_FALSE(r.v_f.has_value());
  EXPECT_EQ(r.v, Vec2(1.0, 0.0));
}

TEST(Field, ZeroGoalHolds) {
  const auto field = make();
  const std::vector<Feature> features = {{{100.0, 400.0}, true}};
  const auto r = field.evaluate(features, Vec2::Zero(), {0.0, 0.0});
  EXPECT_EQ(r.v, Vec2::Zero());
  EXPECT_EQ(r.goal_image, Vec2::Zero());
  EXPECT_FALSE(r.v_f.has_value());
  EXPECT_EQ(r.charged, 0U);
}

TEST(Field, FeatureAtPcIsHarmless) {
  FieldParams p;
  p.r_px = 0.0;
  const auto field = make(p);
  const std::vector<Feature> features = {{{10.0, 20.0}, true}};
  std::vector<Charge> charges(1);
  const auto r = field.evaluate(features, {1.0, 0.0}, {10.0, 20.0}, charges);
  EXPECT_EQ(r.force, Vec2::Zero());
  EXPECT_EQ(charges[0].theta_rad, 0.0);
  EXPECT_TRUE(std::isfinite(r.v.x()));
  EXPECT_EQ(r.v, Vec2(1.0, 0.0));
}

TEST(Field, NonFiniteInputIsRejectedNotPropagated) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto field = make();
  const std::vector<Feature> features = {
      {{nan, 1.0}, true}, {{1.0, inf}, true}, {{0.0, 400.0}, true}};
  const auto r = field.evaluate(features, {1.0, 0.0}, {0.0, 0.0});
  EXPECT_EQ(r.rejected, 2U);
  EXPECT_EQ(r.charged, 1U);
  EXPECT_TRUE(r.v.allFinite());

  const auto bad_goal = field.evaluate(features, {nan, 1.0}, {0.0, 0.0});
  EXPECT_EQ(bad_goal.v, Vec2::Zero());
  const auto bad_pc = field.evaluate(features, {1.0, 0.0}, {inf, 0.0});
  EXPECT_EQ(bad_pc.v, Vec2::Zero());
}

TEST(Field, OutliersIgnoredUnlessRepulsive) {
  const std::vector<Feature> features = {{{400.0, 0.0}, false}};
  const auto off = make().evaluate(features, {0.0, 1.0}, {0.0, 0.0});
  EXPECT_EQ(off.charged, 0U);
  EXPECT_EQ(off.force, Vec2::Zero());

  FieldParams p;
  p.repulsive_weight = 0.5;
  std::vector<Charge> charges(1);
  const auto on = make(p).evaluate(features, {0.0, 1.0}, {0.0, 0.0}, charges);
  EXPECT_EQ(on.charged, 1U);
  EXPECT_NEAR(charges[0].q, -0.5, kTol);
  EXPECT_NEAR(on.force.x(), -0.5, kTol);  // pushes away from the outlier
  ASSERT_TRUE(on.v_f.has_value());
  EXPECT_NEAR(on.v_f->x(), -1.0, kTol);
}

TEST(Field, LambdaOneIsGoalLambdaZeroIsFeatures) {
  const std::vector<Feature> features = {{{100.0, 300.0}, true}, {{250.0, -80.0}, true}};
  const Vec2 goal(1.0, 1.0);
  FieldParams p;
  p.lambda = 1.0;
  const auto one = make(p).evaluate(features, goal, {0.0, 0.0});
  EXPECT_NEAR((one.v - goal.normalized()).norm(), 0.0, kTol);
  p.lambda = 0.0;
  const auto zero = make(p).evaluate(features, goal, {0.0, 0.0});
  ASSERT_TRUE(zero.v_f.has_value());
  EXPECT_NEAR((zero.v - *zero.v_f).norm(), 0.0, kTol);
}

TEST(Field, RecordedAndFastPathsAgree) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 720.0);
  std::uniform_real_distribution<double> v(0.0, 480.0);
  std::vector<Feature> features(100);
  for (auto& f : features) {
    f.p_px = {u(rng), v(rng)};
    f.inlier = rng() % 5 != 0;
  }
  FieldParams p;
  p.repulsive_weight = 0.3;
  const auto field = make(p);
  std::vector<Charge> charges(features.size());
  for (int i = 0; i < 50; ++i) {
    const Vec2 pc(u(rng), v(rng));
    const Vec2 goal(u(rng) - 360.0, v(rng) - 240.0);
    const auto fast = field.evaluate(features, goal, pc);
    const auto recorded = field.evaluate(features, goal, pc, charges);
    EXPECT_NEAR((fast.force - recorded.force).norm(), 0.0, 1e-12);
    EXPECT_NEAR((fast.v - recorded.v).norm(), 0.0, 1e-12);
    EXPECT_EQ(fast.charged, recorded.charged);
  }
}

// ---- properties -------------------------------------------------------------------------------

std::vector<Feature> random_set(std::mt19937& rng, std::size_t n, double spread) {
  std::normal_distribution<double> d(0.0, spread);
  std::vector<Feature> features(n);
  for (auto& f : features) {
    f.p_px = {d(rng), d(rng)};
  }
  return features;
}

Vec2 mirror(const Vec2& p, const Vec2& axis) {
  const Vec2 a = axis.normalized();
  return 2.0 * p.dot(a) * a - p;
}

TEST(FieldProperty, MirroredFeaturesMirrorTheForce) {
  std::mt19937 rng(11);
  const auto field = make(fig3());
  for (int trial = 0; trial < 100; ++trial) {
    const auto features = random_set(rng, 60, 250.0);
    const Vec2 goal(std::cos(trial * 0.37), std::sin(trial * 0.37));
    auto mirrored = features;
    for (auto& f : mirrored) {
      f.p_px = mirror(f.p_px, goal);
    }
    const auto a = field.evaluate(features, goal, Vec2::Zero());
    const auto b = field.evaluate(mirrored, goal, Vec2::Zero());
    EXPECT_NEAR((mirror(a.force, goal) - b.force).norm(), 0.0, 1e-9) << "trial " << trial;
  }
}

TEST(FieldProperty, ScalingDistancesWithRAndSLeavesForceUnchanged) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 100; ++trial) {
    const auto features = random_set(rng, 80, 300.0);
    const double k = 0.25 + 0.05 * trial;
    FieldParams p;
    FieldParams scaled = p;
    scaled.r_px *= k;
    scaled.s_px *= k;
    auto moved = features;
    for (auto& f : moved) {
      f.p_px *= k;
    }
    const Vec2 goal(1.0, -0.4);
    const auto a = make(p).evaluate(features, goal, Vec2::Zero());
    const auto b = make(scaled).evaluate(moved, goal, Vec2::Zero());
    EXPECT_NEAR((a.force - b.force).norm(), 0.0, 1e-9) << "k = " << k;
  }
}

TEST(FieldProperty, UniformRingPullsAlongTheGoal) {
  for (const double goal_deg : {0.0, 33.0, 90.0, 181.0, 270.0}) {
    const Vec2 goal(std::cos(goal_deg * kDegToRad), std::sin(goal_deg * kDegToRad));
    std::vector<Feature> ring;
    constexpr int kN = 360;
    for (int i = 0; i < kN; ++i) {
      const double a = 2.0 * kPi * i / kN + 0.0123;
      ring.push_back({{300.0 * std::cos(a), 300.0 * std::sin(a)}, true});
    }
    const auto r = make().evaluate(ring, goal, Vec2::Zero());
    ASSERT_TRUE(r.v_f.has_value());
    EXPECT_NEAR((*r.v_f - goal).norm(), 0.0, 1e-3) << goal_deg;
  }
}

TEST(FieldProperty, ChargesAreInUnitIntervalAndZeroBeyondThetaCs) {
  std::mt19937 rng(13);
  const auto field = make();
  const auto features = random_set(rng, 100, 200.0);
  std::vector<Charge> charges(features.size());
  const auto r = field.evaluate(features, {0.3, 0.9}, Vec2::Zero(), charges);
  for (std::size_t i = 0; i < r.charged; ++i) {
    EXPECT_GE(charges[i].q, 0.0);
    EXPECT_LE(charges[i].q, 1.0);
    EXPECT_GE(charges[i].theta_rad, 0.0);
    EXPECT_LE(charges[i].theta_rad, kPi);
    if (charges[i].theta_rad >= field.theta_cs()) {
      EXPECT_EQ(charges[i].q, 0.0);
    }
  }
}

// ---- parameter validation -----------------------------------------------------------------------

TEST(Params, OutOfRangeRejectedWithTheName) {
  auto expect_bad = [](const FieldParams& p, const std::string& name) {
    const auto r = PotentialField::create(p);
    ASSERT_FALSE(r.has_value()) << name;
    EXPECT_EQ(r.error().field, name);
    EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  };
  FieldParams p;
  p.lambda = -0.1;
  expect_bad(p, "lambda");
  p = {};
  p.lambda = 1.5;
  expect_bad(p, "lambda");
  p = {};
  p.theta_cs_hat_rad = 0.0;
  expect_bad(p, "theta_cs_deg");
  p = {};
  p.theta_cs_hat_rad = 2.0 * kPi;
  expect_bad(p, "theta_cs_deg");
  p = {};
  p.s_px = 0.0;
  expect_bad(p, "s_px");
  p = {};
  p.r_px = -1.0;
  expect_bad(p, "r_px");
  p = {};
  p.lambda = std::numeric_limits<double>::quiet_NaN();
  expect_bad(p, "lambda");
  p = {};
  p.repulsive_weight = 2.0;
  expect_bad(p, "repulsive_weight");
  EXPECT_TRUE(PotentialField::create(FieldParams{}).has_value());
  EXPECT_TRUE(PotentialField::create(fig3()).has_value());
}

}  // namespace
}  // namespace fbpf::core::pf
