// Scenarios replayed at exact times against the plant: take-off, goal, landing, each failsafe
// and its recovery, guards, output modes, replay determinism, no allocation in step().
#include "core/control/flight_controller.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/control/failsafe_monitors.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/unit/control/rig.hpp"

namespace fbpf::core::control {
namespace {

using testing::kStepNs;
using testing::Rig;
using testing::test_params;
using S = FlightState;
constexpr std::int64_t kMs = kNsPerMs;

// Time of the first event of `kind` (and `reason`) relative to `since`, in ms; −1 if none.
std::int64_t event_ms(const Rig& rig, EventKind kind, Reason reason, std::int64_t since) {
  for (const Event& e : rig.events) {
    if (e.kind == kind && (reason == Reason::kNone || e.reason == reason) && e.t_ns >= since) {
      return (e.t_ns - since) / kMs;
    }
  }
  return -1;
}

std::int64_t state_ms(const Rig& rig, S to, std::int64_t since) {
  for (const Event& e : rig.events) {
    if (e.kind == EventKind::kStateChanged && e.to == to && e.t_ns >= since) {
      return (e.t_ns - since) / kMs;
    }
  }
  return -1;
}

// When the sub-state `sub` was entered, relative to `since`, in ms; −1 if it was not.
std::int64_t sub_state_ms(const Rig& rig, FlightSubState sub, std::int64_t since) {
  for (const auto& [t, entered] : rig.sub_states) {
    if (entered == sub && t >= since) {
      return (t - since) / kMs;
    }
  }
  return -1;
}

TEST(Scenario, TakeOffGoalLanding) {
  Rig rig;
  const std::int64_t t0 = rig.t_ns;
  const StepOutput& first = rig.command(CommandKind::kTakeOff);
  EXPECT_EQ(first.state, S::kArmed);
  EXPECT_EQ(first.setpoint.kind, SetpointKind::kRpyt);
  EXPECT_EQ(first.setpoint.thrust, 0);  // the zero-thrust unlock
  EXPECT_EQ(first.sub_state, FlightSubState::kTakeOffPending);
  // The unlock streams for exactly unlock_ms = 200 ms, then the climb starts.
  EXPECT_EQ(state_ms(rig, S::kTakingOff, t0), -1);
  ASSERT_TRUE(rig.run_until_state(S::kTakingOff, 1.0));
  EXPECT_EQ(state_ms(rig, S::kTakingOff, t0), 200);
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kNone);
  EXPECT_GT(rig.last.setpoint.thrust, 10000);
  // 0.5 m at 0.3 m/s climb: the hover within 1.6 .. 3 s.
  ASSERT_TRUE(rig.run_until_state(S::kHovering, 5.0));
  const std::int64_t hover_ms = state_ms(rig, S::kHovering, t0);
  EXPECT_GE(hover_ms, 1600);
  EXPECT_LE(hover_ms, 3000);
  rig.run_for(2.0);
  EXPECT_NEAR(rig.plant.position_m.z(), 0.5, 0.02);
  EXPECT_NEAR(rig.plant.position_m.x(), 0.5, 0.02);
  EXPECT_NEAR(rig.last.telemetry.hover_thrust, 34290.0, 300.0);

  // 3 m at 0.3 m/s with no features: about 10 s plus the slow-down.
  const std::int64_t t_goto = rig.t_ns;
  rig.go_to(3.5, 1.5);
  EXPECT_EQ(rig.last.state, S::kNavigating);
  rig.run_for(3.0);
  EXPECT_NEAR(rig.last.telemetry.velocity_mps.x(), 0.3, 0.03);  // cruise
  EXPECT_DOUBLE_EQ(rig.last.telemetry.lambda, 1.0);             // no vision at all: goal only
  ASSERT_TRUE(rig.run_until_state(S::kHovering, 20.0));
  const std::int64_t goal_ms = event_ms(rig, EventKind::kGoalReached, Reason::kNone, t_goto);
  EXPECT_GE(goal_ms, 9000);
  EXPECT_LE(goal_ms, 13000);
  EXPECT_LE(std::hypot(rig.plant.position_m.x() - 3.5, rig.plant.position_m.y() - 1.5), 0.15);
  rig.run_for(2.0);
  EXPECT_NEAR(rig.plant.position_m.x(), 3.5, 0.03);

  const std::int64_t t_land = rig.t_ns;
  rig.command(CommandKind::kLand);
  EXPECT_EQ(rig.last.state, S::kLanding);  // a commanded landing: no sub-state
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kNone);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));
  const std::int64_t land_ms = state_ms(rig, S::kIdle, t_land);
  EXPECT_GE(land_ms, 2000);  // 0.5 m at 0.2 m/s
  EXPECT_LE(land_ms, 3500);
  EXPECT_EQ(rig.last.setpoint.thrust, 0);
  rig.run_for(0.5);
  EXPECT_LT(rig.plant.position_m.z(), 1e-9);
  EXPECT_LT(rig.plant.touchdown_speed_mps, 1.0);
}

TEST(Scenario, PoseStaleDescentAndRecovery) {
  Rig rig;
  ASSERT_TRUE(rig.take_off());
  rig.run_for(1.0);
  rig.events.clear();
  const std::int64_t t_cut = rig.t_ns;  // the last pose is stamped t_cut − 10 ms
  rig.pose_enabled = false;
  rig.run_for(0.5);
  // Age > 100 ms first at t_cut + 100 ms (age 110 ms): raised and descending at once.
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeRaised, Reason::kPoseStale, t_cut), 100);
  EXPECT_EQ(state_ms(rig, S::kLanding, t_cut), 100);
  EXPECT_EQ(sub_state_ms(rig, FlightSubState::kBlindDescent, t_cut), 100);
  EXPECT_EQ(rig.last.state, S::kLanding);
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kBlindDescent);
  EXPECT_LT(rig.last.setpoint.thrust, 34290);
  const double z_before = rig.plant.position_m.z();
  EXPECT_LT(z_before, 0.5);
  // Poses return at t_cut + 500 ms; fresh for 200 ms → recovered and hovering.
  const std::int64_t t_back = rig.t_ns;
  rig.pose_enabled = true;
  rig.run_for(0.5);
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeCleared, Reason::kNone, t_back), 200);
  EXPECT_EQ(state_ms(rig, S::kHovering, t_back), 200);
  EXPECT_EQ(sub_state_ms(rig, FlightSubState::kNone, t_back), 200);
  EXPECT_EQ(rig.last.failsafes & failsafe_bit(Failsafe::kPoseStale), 0U);
  rig.run_for(2.0);
  EXPECT_EQ(rig.last.state, S::kHovering);
  EXPECT_GT(rig.plant.position_m.z(), 0.1);  // caught before the ground
}

TEST(Scenario, PoseLostForGoodLandsBlind) {
  Rig rig;
  ASSERT_TRUE(rig.take_off());
  rig.run_for(1.0);
  rig.pose_enabled = false;
  const std::int64_t t_cut = rig.t_ns;
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));
  ASSERT_NE(rig.find(EventKind::kStateChanged, Reason::kBlindDescentDone), nullptr);
  // 0.45 m (to touchdown height) at 0.3 m/s after 0.3 s of 1 m/s² : 0.15 + 1.35 s.
  EXPECT_NEAR(static_cast<double>(state_ms(rig, S::kIdle, t_cut)), 100.0 + 1650.0, 30.0);
  rig.run_for(1.0);
  EXPECT_LT(rig.plant.position_m.z(), 1e-9);
  EXPECT_LT(rig.plant.touchdown_speed_mps, 1.0);  // a descent, not a drop
}

// Features that lie in the image like a textured patch on the floor at world `centre`.
std::vector<pf::Feature> floor_patch(const Rig& rig, const Vec2& centre, double half_m) {
  std::vector<pf::Feature> out;
  const Vec3 p = rig.plant.position_m;
  const double h = std::max(p.z(), 0.05);
  const double c = std::cos(rig.plant.yaw_rad);
  const double s = std::sin(rig.plant.yaw_rad);
  for (int i = -4; i <= 4; ++i) {
    for (int j = -4; j <= 4; ++j) {
      const Vec2 w = centre + Vec2(i, j) * (half_m / 4.0) - p.head<2>();
      const double xb = c * w.x() + s * w.y();
      const double yb = -s * w.x() + c * w.y();
      // Downward camera: u = cx − f·y_b/h, v = cy − f·x_b/h.
      const Vec2 px(360.0 - 208.0 * yb / h, 240.0 - 208.0 * xb / h);
      if (px.x() >= 0.0 && px.x() < 720.0 && px.y() >= 0.0 && px.y() < 480.0) {
        out.push_back({.p_px = px, .inlier = true});
      }
    }
  }
  return out;
}

// Vision of a 0.8 m patch at world `centre` with `inliers` inliers (read on every step).
constexpr std::size_t kGoodInliers = 100;
void see_patch(Rig& rig, const Vec2& centre, const std::size_t& inliers) {
  rig.see([centre](const Rig& r) { return floor_patch(r, centre, 0.4); }, inliers);
}

// Takes off, navigates towards (3.5, 1.5) for `cruise_s` (then on to a step that is a multiple
// of `align_ns` from the origin), clears the events and drops the inliers to `low`; returns
// that time.
std::int64_t lose_vision_while_navigating(Rig& rig, std::size_t& inliers, double cruise_s,
                                          std::size_t low, std::int64_t align_ns = kMs) {
  EXPECT_TRUE(rig.take_off());
  rig.go_to(3.5, 1.5);
  rig.run_for(cruise_s);
  while ((rig.t_ns - Rig::kOriginNs) % align_ns != 0) {
    rig.tick();
  }
  rig.events.clear();
  inliers = low;
  return rig.t_ns;
}

struct RouteRun {
  double max_y_m = 0.0;
  double max_lambda = 0.0;
  bool feature_action = false;
  bool reached = false;
  Vec3 end_m = Vec3::Zero();
};

// Flies from (0.5, 1.5) to (3.5, 1.5) with a textured patch beside the straight line, centred
// at (2.0, 2.2): the FBPF bends the path towards it.
RouteRun fly_past_patch(const ControlParams& params) {
  Rig rig(params);
  see_patch(rig, Vec2(2.0, 2.2), kGoodInliers);  // localization itself stays fine
  RouteRun run;
  if (!rig.take_off()) {
    return run;
  }
  rig.go_to(3.5, 1.5);
  run.reached = rig.run_until(
      [&](const StepOutput& o) {
        run.max_y_m = std::max(run.max_y_m, o.telemetry.position_m.y());
        run.max_lambda = std::max(run.max_lambda, o.telemetry.lambda);
        run.feature_action = run.feature_action || o.telemetry.feature_present;
        return o.state == S::kHovering;
      },
      40.0);
  run.end_m = rig.plant.position_m;
  return run;
}

TEST(Scenario, FeaturesPullTheRouteSidewaysThenStallAtTheEdge) {
  // λ = 0.45 < 0.5: leaving the patch its features lie behind, v̄ = (2λ − 1)ĝ points back, and
  // the vehicle stalls at the patch's edge (docs/experiment.md, finding 2).
  const RouteRun run = fly_past_patch(testing::test_params());
  EXPECT_TRUE(run.feature_action);
  EXPECT_GT(run.max_y_m, 1.7);
  EXPECT_FALSE(run.reached);
  EXPECT_LT(run.end_m.x(), 3.0);
  EXPECT_GT(run.end_m.y(), 1.7);  // stalled on the patch, not on the straight line
  EXPECT_DOUBLE_EQ(run.max_lambda, 0.45);
}

TEST(Scenario, LambdaAdaptationEscapesTheEdgeStall) {
  ControlParams params = testing::test_params();
  params.shaping.lambda_adapt.enabled = true;
  const RouteRun run = fly_past_patch(params);
  EXPECT_TRUE(run.feature_action);
  EXPECT_GT(run.max_y_m, 1.7);  // still drawn to the texture
  EXPECT_TRUE(run.reached);
  EXPECT_GT(run.max_lambda, 0.5);  // it had to pass 0.5 to creep forward
  EXPECT_LE(run.max_lambda, params.shaping.lambda_adapt.lambda_max);
  EXPECT_LE(std::hypot(run.end_m.x() - 3.5, run.end_m.y() - 1.5), 0.15);
}

TEST(Scenario, VisionLostGoalOnlyAndRecovery) {
  Rig rig;
  std::size_t inliers = 100;
  see_patch(rig, Vec2(2.0, 2.2), inliers);
  const std::int64_t t_low = lose_vision_while_navigating(rig, inliers, 1.0, 10);
  rig.run_for(0.5);
  // The localization rule: the third low frame in a row (a frame per step here) is lost.
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeRaised, Reason::kVisionInliersLow, t_low), 20);
  EXPECT_EQ(rig.last.state, S::kNavigating);
  EXPECT_DOUBLE_EQ(rig.last.telemetry.lambda, 1.0);  // goal only
  EXPECT_FALSE(rig.last.telemetry.feature_present);
  // Inliers between the thresholds (30 ≤ n < 40) neither raise nor clear.
  const std::int64_t t_mid = rig.t_ns;
  inliers = 35;
  rig.run_for(1.0);
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeCleared, Reason::kNone, t_mid), -1);
  const std::int64_t t_ok = rig.t_ns;
  inliers = 100;
  rig.run_for(0.5);
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeCleared, Reason::kNone, t_ok), 300);
  EXPECT_DOUBLE_EQ(rig.last.telemetry.lambda, 0.45);
  // A stale result (the tracker stopped) raises at once after vision_stale = 300 ms.
  const std::int64_t t_stale = rig.t_ns;
  auto source = rig.vision_source;
  rig.vision_source = nullptr;  // the last result stays, its stamp ages
  rig.run_for(0.5);
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeRaised, Reason::kVisionStale, t_stale), 300);
  rig.vision_source = source;
  rig.run_for(0.5);
  EXPECT_NE(rig.find(EventKind::kFailsafeCleared), nullptr);
  EXPECT_EQ(rig.last.state, S::kNavigating);
}

// The rule counts the tracker's frames, not the steps that repeat the latest one.
TEST(Scenario, VisionLostCountsFramesNotSteps) {
  Rig rig;
  std::size_t inliers = 100;
  see_patch(rig, Vec2(2.0, 2.2), inliers);
  const auto every_step = rig.vision_source;
  rig.vision_source = [&](const Rig& r) {
    // A new frame every 40 ms (25 Hz); the steps in between repeat it.
    return (r.t_ns - Rig::kOriginNs) % (40 * kMs) == 0 ? every_step(r) : r.vision;
  };
  // A frame is due at t_low.
  const std::int64_t t_low = lose_vision_while_navigating(rig, inliers, 1.0, 10, 40 * kMs);
  rig.run_for(0.5);
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeRaised, Reason::kVisionInliersLow, t_low), 80);
}

TEST(Scenario, VisionLostHoldThenLand) {
  ControlParams params = testing::test_params();
  params.failsafe.vision_action = VisionLossAction::kHold;
  params.failsafe.vision_hold_timeout_ns = 2 * kNsPerS;
  Rig rig(params);
  std::size_t inliers = 100;
  see_patch(rig, Vec2(2.0, 1.5), inliers);
  const std::int64_t t_low = lose_vision_while_navigating(rig, inliers, 2.0, 0);
  rig.run_for(1.0);
  const double x_hold = rig.plant.position_m.x();
  rig.run_for(0.5);
  EXPECT_NEAR(rig.plant.position_m.x(), x_hold, 0.03);  // holding, not flying on
  ASSERT_TRUE(rig.run_until_state(S::kLanding, 3.0));
  // Raised at the third low frame (+20 ms), held for 2 s, then landing.
  EXPECT_EQ(sub_state_ms(rig, FlightSubState::kVisionHold, t_low), 20);
  EXPECT_EQ(state_ms(rig, S::kLanding, t_low), 2020);
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kNone);
  EXPECT_NE(rig.find(EventKind::kStateChanged, Reason::kVisionHoldTimeout), nullptr);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));
}

TEST(Scenario, GeofenceBreachHoversThenLands) {
  Rig rig;
  ASSERT_TRUE(rig.take_off());
  rig.go_to(3.5, 1.5);
  rig.run_for(1.0);
  rig.events.clear();
  // A gust carries it past y_max = 3.5.
  rig.plant.position_m.y() = 3.55;
  const std::int64_t t_breach = rig.t_ns;
  rig.tick();
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeRaised, Reason::kGeofenceBreach, t_breach), 0);
  EXPECT_EQ(rig.last.state, S::kHovering);
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kGeofenceHold);
  EXPECT_EQ(rig.controller.sub_state(), FlightSubState::kGeofenceHold);
  // A new goal is refused while the breach sequence runs.
  const StepOutput& refused = rig.go_to(2.0, 1.5, 9);
  EXPECT_EQ(refused.state, S::kHovering);
  const Event* rejected = rig.find(EventKind::kCommandRejected);
  ASSERT_NE(rejected, nullptr);
  EXPECT_EQ(rejected->reason, Reason::kGeofenceBreach);
  // It flies back inside the margin (cleared), then lands after the 2 s hover.
  ASSERT_TRUE(rig.run_until_state(S::kLanding, 3.0));
  EXPECT_EQ(state_ms(rig, S::kLanding, t_breach), 2000);
  EXPECT_EQ(sub_state_ms(rig, FlightSubState::kGeofenceLanding, t_breach), 2000);
  EXPECT_NE(rig.find(EventKind::kFailsafeCleared), nullptr);
  EXPECT_LE(rig.plant.position_m.y(), 3.45);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kNone);
}

TEST(Tuning, RetuneInFlightChangesTheFieldAndTheGoalLawOrNothing) {
  Rig rig;
  rig.command(CommandKind::kTakeOff);
  ASSERT_TRUE(rig.run_until_state(S::kHovering, 5.0));
  rig.go_to(3.5, 1.5);
  rig.run_for(2.0);
  // No vision here: goal-only (λ = 1 used), the field's λ₀ stays the configured one.
  EXPECT_DOUBLE_EQ(rig.controller.field().lambda, 0.45);
  EXPECT_NEAR(rig.last.telemetry.goal_velocity_mps.norm(), 0.3, 1e-9);

  GoalParams goal = testing::test_params().goal;
  goal.cruise_speed_mps = 0.5;
  pf::FieldParams field;
  field.lambda = 0.8;
  ASSERT_TRUE(rig.controller.retune(goal, field));
  rig.tick();
  EXPECT_DOUBLE_EQ(rig.controller.field().lambda, 0.8);
  EXPECT_NEAR(rig.last.telemetry.goal_velocity_mps.norm(), 0.5, 1e-9);
  EXPECT_EQ(rig.last.state, S::kNavigating);  // the flight goes on

  // Out of range: refused, naming the parameter, and nothing changes.
  field.lambda = 1.5;
  const auto bad_field = rig.controller.retune(goal, field);
  ASSERT_FALSE(bad_field);
  EXPECT_NE(bad_field.error().message.find("lambda"), std::string::npos);
  goal.cruise_speed_mps = -1.0;
  field.lambda = 0.2;
  EXPECT_FALSE(rig.controller.retune(goal, field));
  rig.tick();
  EXPECT_DOUBLE_EQ(rig.controller.field().lambda, 0.8);
  EXPECT_NEAR(rig.last.telemetry.goal_velocity_mps.norm(), 0.5, 1e-9);
}

TEST(Vocabulary, EverySubStateHasAName) {
  for (std::size_t i = 0; i < kFlightSubStateCount; ++i) {
    EXPECT_STRNE(to_string(static_cast<FlightSubState>(i)), "?") << i;
  }
  EXPECT_STREQ(to_string(FlightSubState::kBlindDescent), "blind_descent");
}

TEST(Guards, RejectionsSayWhy) {
  Rig rig;
  rig.pose_enabled = false;  // no pose yet
  rig.command(CommandKind::kArm, 1);
  ASSERT_NE(rig.find(EventKind::kCommandRejected), nullptr);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kPoseStale);
  EXPECT_EQ(rig.last.state, S::kIdle);
  rig.pose_enabled = true;
  rig.run_for(0.3);
  rig.events.clear();

  Command high;
  high.kind = CommandKind::kTakeOff;
  high.height_m = 5.0;  // above the fence's z_max
  rig.tick(high);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kHeightOutOfRange);
  high.height_m = 0.05;  // below min_height
  rig.events.clear();
  rig.tick(high);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kHeightOutOfRange);

  ASSERT_TRUE(rig.take_off());
  rig.events.clear();
  rig.go_to(10.0, 1.5);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kGoalOutsideGeofence);
  rig.events.clear();
  rig.go_to(std::nan(""), 1.5);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kGoalNotFinite);
  rig.events.clear();
  Command low;
  low.kind = CommandKind::kGoTo;
  low.goal_xy_m = Vec2(2.0, 1.5);
  low.z_m = 0.05;
  rig.tick(low);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kHeightOutOfRange);
  EXPECT_EQ(rig.last.state, S::kHovering);
  for (const Event& e : rig.events) {
    EXPECT_STRNE(to_string(e.reason), "?");
  }
}

TEST(Guards, ArmTimeoutAndTakeoffTimeout) {
  Rig rig;
  rig.tick();
  const std::int64_t t_arm = rig.t_ns;
  rig.command(CommandKind::kArm);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 31.0));
  EXPECT_EQ(state_ms(rig, S::kIdle, t_arm), 30000);
  EXPECT_NE(rig.find(EventKind::kStateChanged, Reason::kArmTimeout), nullptr);

  testing::PlantParams weak;
  weak.thrust_scale = 0.45;  // cannot lift off
  Rig heavy(testing::test_params(), pf::FieldParams{}, weak);
  heavy.command(CommandKind::kTakeOff);
  ASSERT_TRUE(heavy.run_until_state(S::kTakingOff, 1.0));
  const std::int64_t t_climb = heavy.t_ns - kNsPerMs * 10;
  ASSERT_TRUE(heavy.run_until_state(S::kIdle, 12.0));
  EXPECT_EQ(state_ms(heavy, S::kLanding, t_climb), 10000);
  EXPECT_NE(heavy.find(EventKind::kStateChanged, Reason::kTakeoffTimeout), nullptr);
}

TEST(Inputs, StepGapsTimeGoingBackAndBadPoses) {
  Rig rig;
  ASSERT_TRUE(rig.take_off());
  rig.events.clear();
  rig.t_ns += 140 * kMs;  // the control loop stalled: 150 ms since the last step
  rig.tick();
  EXPECT_NE(rig.find(EventKind::kStepGap), nullptr);
  EXPECT_DOUBLE_EQ(rig.last.telemetry.dt_s, 0.1);  // clamped to max_step_gap
  rig.events.clear();

  rig.t_ns -= 50 * kMs;  // time goes back
  rig.tick();
  EXPECT_NE(rig.find(EventKind::kInputRejected, Reason::kTimeWentBack), nullptr);
  EXPECT_EQ(rig.last.state, S::kHovering);
  rig.run_for(0.2);
  rig.events.clear();

  PoseInput bad = rig.plant.pose(rig.t_ns);
  bad.position_m.x() = std::nan("");
  rig.pose_enabled = false;
  rig.pose = bad;
  rig.tick();
  EXPECT_NE(rig.find(EventKind::kInputRejected, Reason::kNonFinite), nullptr);
  EXPECT_TRUE(std::isfinite(rig.last.telemetry.position_m.x()));
  rig.events.clear();
  rig.pose = rig.plant.pose(rig.t_ns - 500 * kMs);  // older than the last accepted
  rig.tick();
  EXPECT_NE(rig.find(EventKind::kInputRejected, Reason::kTimeWentBack), nullptr);
  rig.pose_enabled = true;
  rig.run_for(0.5);
  EXPECT_EQ(rig.last.state, S::kHovering);
}

// issue 18: a pose stamped in the future is refused (and reported), is not fresh, and the real
// poses after it are accepted, not rejected as time going back.
TEST(Inputs, APoseFromTheFutureIsRefusedAndDoesNotPoisonTheRest) {
  Rig rig;
  ASSERT_TRUE(rig.take_off());
  rig.events.clear();
  rig.pose_enabled = false;
  rig.pose = rig.plant.pose(rig.t_ns + 10'000 * kMs);  // 10 s ahead
  rig.pose.position_m.z() += 0.5;
  rig.tick();
  EXPECT_NE(rig.find(EventKind::kInputRejected, Reason::kFromFuture), nullptr);
  EXPECT_LT(rig.last.telemetry.position_m.z(), rig.pose.position_m.z() - 0.25);
  // Within the tolerance (a clock-mapping error) a pose is still taken.
  rig.events.clear();
  rig.pose = rig.plant.pose(rig.t_ns + 10 * kMs);
  rig.tick();
  EXPECT_EQ(rig.find(EventKind::kInputRejected), nullptr);
  rig.pose_enabled = true;
  rig.run_for(0.5);
  EXPECT_EQ(rig.find(EventKind::kInputRejected, Reason::kTimeWentBack), nullptr);
  EXPECT_EQ(rig.find(EventKind::kFailsafeRaised), nullptr);
  EXPECT_EQ(rig.last.state, S::kHovering);
  EXPECT_EQ(std::string(to_string(Reason::kFromFuture)), "stamped in the future");
}

// issue 18: a landing over an obstacle (the surface 0.3 m above the take-off ground) ends: the
// thrust falls low and the height stays put, so it is a touchdown (it went on forever before).
TEST(Landing, OverAnObstacleTouchesDown) {
  Rig rig;
  ASSERT_TRUE(rig.take_off());
  rig.plant.floor_z_m = 0.3;
  rig.events.clear();
  rig.command(CommandKind::kLand);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));
  ASSERT_NE(rig.find(EventKind::kStateChanged, Reason::kTouchdown), nullptr);
  EXPECT_NEAR(rig.plant.position_m.z(), 0.3, 0.01);
  EXPECT_EQ(rig.last.setpoint.thrust, 0);
}

// With that detection slowed past the landing timeout, the timeout turns the motors off.
TEST(Landing, TimesOutWhenNoTouchdownIsSeen) {
  ControlParams slow = testing::test_params();
  slow.flight.touchdown_settle_ns = 60 * kNsPerS;
  slow.flight.land_timeout_ns = 8 * kNsPerS;
  Rig late(slow);
  ASSERT_TRUE(late.take_off());
  late.plant.floor_z_m = 0.3;
  late.events.clear();
  late.command(CommandKind::kLand);
  const std::int64_t t_land = late.t_ns - testing::kStepNs;
  ASSERT_TRUE(late.run_until_state(S::kIdle, 12.0));
  ASSERT_NE(late.find(EventKind::kStateChanged, Reason::kLandTimeout), nullptr);
  EXPECT_EQ(late.find(EventKind::kStateChanged, Reason::kTouchdown), nullptr);
  EXPECT_NEAR(static_cast<double>(late.t_ns - t_land) * 1e-9, 8.0, 0.05);
}

TEST(Outputs, EveryStepStreamsASetpoint) {
  Rig rig;
  std::int64_t last_t = rig.t_ns;
  std::int64_t max_gap = 0;
  rig.command(CommandKind::kTakeOff);
  rig.run_until(
      [&](const StepOutput& o) {
        // Each step yields a setpoint the radio sends at once: the gap is the step period.
        max_gap = std::max(max_gap, rig.t_ns - last_t);
        last_t = rig.t_ns;
        EXPECT_TRUE(o.setpoint.kind == SetpointKind::kRpyt);
        return o.state == S::kHovering;
      },
      5.0);
  EXPECT_LT(max_gap, kFirmwareWatchdogNs / 10);
  rig.command(CommandKind::kStop);
  EXPECT_EQ(rig.last.state, S::kEmergency);
  EXPECT_EQ(rig.last.setpoint.thrust, 0);
  rig.command(CommandKind::kReset);
  EXPECT_EQ(rig.last.state, S::kIdle);
  EXPECT_EQ(rig.last.setpoint.thrust, 0);
}

TEST(Outputs, VelocityWorldModeStreamsVelocityAndPose) {
  ControlParams params = testing::test_params();
  params.output_mode = OutputMode::kVelocityWorld;
  Rig rig(params);
  rig.tick();
  EXPECT_EQ(rig.last.setpoint.kind, SetpointKind::kStop);
  EXPECT_TRUE(rig.last.setpoint.pose.valid);  // the estimator gets poses before take-off
  EXPECT_DOUBLE_EQ(rig.last.setpoint.pose.position_m.x(), 0.5);
  EXPECT_DOUBLE_EQ(rig.last.setpoint.pose.q_world_body.w(), 1.0);
  rig.command(CommandKind::kTakeOff);
  ASSERT_TRUE(rig.run_until_state(S::kTakingOff, 1.0));
  rig.tick();
  EXPECT_EQ(rig.last.setpoint.kind, SetpointKind::kVelocityWorld);
  EXPECT_GT(rig.last.setpoint.velocity.vz_mps, 0.0);
  EXPECT_LE(rig.last.setpoint.velocity.vz_mps, params.altitude.max_speed_mps);
  // Yaw hold in the generic setpoint is counter-clockwise positive (type 8 is not negated).
  Rig turned(params);
  turned.plant.yaw_rad = -0.2;  // right of the heading held at take-off? hold is set at start
  turned.command(CommandKind::kTakeOff);
  ASSERT_TRUE(turned.run_until_state(S::kTakingOff, 1.0));
  turned.plant.yaw_rad = -0.4;  // turned clockwise since: the hold turns back CCW
  turned.tick();
  EXPECT_GT(turned.last.setpoint.velocity.yaw_rate_rad_s, 0.0);
}

TEST(Replay, SameInputsSameOutputs) {
  const auto fly = [] {
    Rig rig;
    see_patch(rig, Vec2(2.0, 2.2), kGoodInliers);
    rig.take_off();
    rig.go_to(3.5, 1.5);
    std::vector<Setpoint> out;
    out.reserve(500);
    for (int i = 0; i < 500; ++i) {
      out.push_back(rig.tick().setpoint);
    }
    return out;
  };
  const auto a = fly();
  const auto b = fly();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].attitude.roll_rad, b[i].attitude.roll_rad) << i;
    ASSERT_EQ(a[i].attitude.pitch_rad, b[i].attitude.pitch_rad) << i;
    ASSERT_EQ(a[i].thrust, b[i].thrust) << i;
  }
}

TEST(Realtime, StepDoesNotAllocate) {
  auto controller =
      FlightController::create(testing::test_params(), pf::FieldParams{}, testing::test_camera())
          .value();
  std::vector<pf::Feature> features;
  features.reserve(100);
  for (int i = 0; i < 100; ++i) {
    features.push_back({.p_px = Vec2(7.0 * i, 4.7 * i), .inlier = i % 5 != 0});
  }
  PoseInput pose;
  pose.valid = true;
  pose.position_m = Vec3(0.5, 1.5, 0.0);
  VisionInput vision;
  vision.valid = true;
  vision.features = features;
  vision.inlier_count = 80;
  std::int64_t t = kNsPerS;
  Command none;
  Command takeoff;
  takeoff.kind = CommandKind::kTakeOff;
  Command go;
  go.kind = CommandKind::kGoTo;
  go.goal_xy_m = Vec2(3.5, 1.5);
  std::size_t max_events = 0;
  const std::uint64_t before = test::new_count();
  for (int i = 0; i < 2000; ++i) {
    t += 10 * kMs;
    pose.stamp_ns = t;
    vision.stamp_ns = t;
    pose.position_m.z() = std::min(0.5, i * 0.002);
    pose.position_m.x() = std::min(3.0, 0.5 + std::max(0, i - 400) * 0.003);
    const Command& c = i == 1 ? takeoff : (i == 400 ? go : none);
    const StepOutput out = controller.step(t, pose, vision, c);
    max_events = std::max(max_events, out.events.size());
  }
  EXPECT_EQ(controller.state(), S::kNavigating);
  EXPECT_GT(max_events, 0U);
  EXPECT_EQ(test::new_count() - before, 0U);
}

// ---- the vehicle's reports: battery and radio link ------------------------------------------

// A Crazyflie's battery as the daemon reads it over the CRTP log: live readings at `volts`.
void battery(Rig& rig, double volts, std::int8_t pm_state) {
  rig.vehicle.has_battery = true;
  rig.battery_live = true;
  rig.vehicle.battery_v = volts;
  rig.vehicle.pm_state = pm_state;
}

TEST(Battery, LowPowerLandsAndTakeOffIsRefusedUntilItIsCharged) {
  Rig rig;
  battery(rig, 3.9, kPmBattery);
  ASSERT_TRUE(rig.take_off());
  rig.go_to(3.0, 1.5);
  rig.run_for(0.5);
  rig.events.clear();
  // The firmware's verdict (pm.vbat below pm.lowVoltage for 5 s): low power.
  battery(rig, 3.15, kPmLowPower);
  const std::int64_t t_low = rig.t_ns;
  rig.tick();
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeRaised, Reason::kBatteryLow, t_low), 0);
  EXPECT_EQ(rig.last.state, S::kLanding);
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kBatteryLanding);
  EXPECT_NE(rig.last.failsafes & failsafe_bit(Failsafe::kBatteryLow), 0U);
  EXPECT_NE(rig.find(EventKind::kStateChanged, Reason::kBatteryLow), nullptr);
  // A new goal does not resume the flight.
  rig.go_to(2.0, 1.5, 7);
  EXPECT_EQ(rig.last.state, S::kLanding);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));
  EXPECT_LT(rig.plant.position_m.z(), 0.06);

  // On the ground: no take-off while low, then none below the take-off voltage.
  rig.events.clear();
  rig.command(CommandKind::kTakeOff, 8);
  ASSERT_NE(rig.find(EventKind::kCommandRejected), nullptr);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kBatteryLow);
  battery(rig, 3.5, kPmBattery);  // the cell recovers at rest, still below 3.6 V
  rig.run_for(0.3);
  EXPECT_EQ(rig.last.failsafes & failsafe_bit(Failsafe::kBatteryLow), 0U);
  rig.events.clear();
  rig.command(CommandKind::kTakeOff, 9);
  ASSERT_NE(rig.find(EventKind::kCommandRejected), nullptr);
  EXPECT_EQ(rig.find(EventKind::kCommandRejected)->reason, Reason::kBatteryBelowTakeoff);
  EXPECT_STREQ(to_string(Reason::kBatteryBelowTakeoff), "battery below the take-off voltage");
  EXPECT_EQ(rig.last.state, S::kIdle);
  battery(rig, 4.1, kPmBattery);  // a fresh cell
  EXPECT_TRUE(rig.take_off());
}

TEST(Battery, StaleOrAbsentReadingsAreNotJudgedAndTheChecksCanBeTurnedOff) {
  {
    Rig rig;
    battery(rig, 3.1, kPmLowPower);
    rig.battery_live = false;  // one reading, long ago
    rig.vehicle.battery_stamp_ns = rig.t_ns - 10 * kNsPerS;
    EXPECT_TRUE(rig.take_off());
    rig.run_for(0.5);
    EXPECT_EQ(rig.last.state, S::kHovering);
  }
  {
    ControlParams p = test_params();
    p.failsafe.battery_land = false;
    p.failsafe.min_takeoff_voltage_v = 0.0;
    Rig rig(p);
    battery(rig, 3.1, kPmLowPower);
    EXPECT_TRUE(rig.take_off());
    rig.run_for(0.5);
    EXPECT_EQ(rig.last.state, S::kHovering);
  }
  ControlParams bad = test_params();
  bad.failsafe.min_takeoff_voltage_v = 5.0;
  const auto refused = validate(bad);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().field, "failsafe.min_takeoff_voltage_v");
  bad = test_params();
  bad.failsafe.link_lost_ns = -1;
  ASSERT_FALSE(validate(bad));
  EXPECT_EQ(validate(bad).error().field, "failsafe.link_lost_ms");
}

TEST(Link, SilentLinkLandsAndTheLandingGoesOnWhenItComesBack) {
  Rig rig;
  rig.vehicle.has_link = true;
  rig.link_live = true;
  // On the ground a silent link is no failsafe.
  rig.link_live = false;
  rig.vehicle.link_alive_ns = rig.t_ns;
  rig.run_for(1.0);
  EXPECT_EQ(rig.last.failsafes & failsafe_bit(Failsafe::kLinkLost), 0U);
  rig.link_live = true;
  ASSERT_TRUE(rig.take_off());
  rig.go_to(3.0, 1.5);
  rig.run_for(0.5);
  rig.events.clear();
  // The last delivery, then nothing.
  rig.tick();
  rig.link_live = false;
  const std::int64_t t_last = rig.t_ns - kStepNs;
  ASSERT_TRUE(rig.run_until_state(S::kLanding, 2.0));
  // Raised on the first step more than 500 ms after the last delivery.
  EXPECT_EQ(event_ms(rig, EventKind::kFailsafeRaised, Reason::kLinkLost, t_last), 510);
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kLinkLostLanding);
  EXPECT_NE(rig.last.failsafes & failsafe_bit(Failsafe::kLinkLost), 0U);
  // The link comes back: cleared after 200 ms, and the vehicle still lands.
  rig.link_live = true;
  rig.run_for(0.3);
  EXPECT_NE(rig.find(EventKind::kFailsafeCleared, Reason::kLinkRecovered), nullptr);
  EXPECT_EQ(rig.last.state, S::kLanding);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));

  // link_lost_ms = 0 turns it off.
  ControlParams p = test_params();
  p.failsafe.link_lost_ns = 0;
  Rig off(p);
  off.vehicle.has_link = true;
  off.link_live = true;
  ASSERT_TRUE(off.take_off());
  off.link_live = false;
  off.run_for(1.0);
  EXPECT_EQ(off.last.state, S::kHovering);
}

// A pose lost during a failsafe landing (here the link's) and back: the blind descent ends and
// the landing goes on, as what it was; it does not turn into a hover.
TEST(Link, PoseBackDuringTheLandingResumesTheLandingNotAHover) {
  Rig rig;
  rig.vehicle.has_link = true;
  rig.link_live = true;
  ASSERT_TRUE(rig.take_off());
  rig.link_live = false;
  ASSERT_TRUE(rig.run_until_state(S::kLanding, 2.0));
  ASSERT_EQ(rig.last.sub_state, FlightSubState::kLinkLostLanding);
  rig.link_live = true;
  rig.pose_enabled = false;  // and the pose goes stale on the way down
  ASSERT_TRUE(rig.run_until(
      [](const StepOutput& o) { return o.sub_state == FlightSubState::kBlindDescent; }, 1.0));
  rig.pose_enabled = true;
  rig.run_for(0.5);
  EXPECT_EQ(rig.last.state, S::kLanding);
  EXPECT_EQ(rig.last.sub_state, FlightSubState::kLinkLostLanding);
  ASSERT_TRUE(rig.run_until_state(S::kIdle, 10.0));
  EXPECT_EQ(rig.find(EventKind::kStateChanged, Reason::kPoseRecovered), nullptr);
}

}  // namespace
}  // namespace fbpf::core::control
