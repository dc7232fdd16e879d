// The flight state machine's full state × event table: every command in every state, and the
// condition events (pose lost, geofence breach, vision lost) in every state.
#include <array>
#include <string>

#include <gtest/gtest.h>

#include "tests/unit/control/rig.hpp"

namespace fbpf::core::control {
namespace {

using testing::Rig;
using S = FlightState;
using C = CommandKind;

constexpr std::array<S, kFlightStateCount> kStates = {
    S::kIdle, S::kArmed, S::kTakingOff, S::kHovering, S::kNavigating, S::kLanding, S::kEmergency};

// Brings the rig into `state` through the commands and conditions a flight would use.
void bring_to(Rig& rig, S state) {
  rig.tick();
  switch (state) {
    case S::kIdle:
      break;
    case S::kArmed:
      rig.command(C::kArm);
      rig.run_for(0.3);  // the zero-thrust unlock has streamed
      break;
    case S::kTakingOff:
      rig.command(C::kTakeOff);
      // Mid-climb: on the ground a landing or a blind descent would end at once.
      ASSERT_TRUE(rig.run_until(
          [](const StepOutput& o) { return o.telemetry.position_m.z() > 0.25; }, 3.0));
      break;
    case S::kHovering:
      ASSERT_TRUE(rig.take_off());
      break;
    case S::kNavigating:
      ASSERT_TRUE(rig.take_off());
      rig.go_to(3.5, 1.5);
      rig.run_for(0.5);
      break;
    case S::kLanding:
      ASSERT_TRUE(rig.take_off());
      rig.command(C::kLand);
      break;
    case S::kEmergency:
      rig.command(C::kStop);
      break;
  }
  ASSERT_EQ(rig.last.state, state);
}

Command command_of(C kind) {
  Command c;
  c.kind = kind;
  c.id = 77;
  c.goal_xy_m = Vec2(2.0, 1.5);
  return c;
}

struct Cell {
  bool accepted;
  S next;
};

// The table: rows = commands (kNone first), columns = states in kStates order.
// ✓ accepted (with the next state), ✗ rejected with "not in this state" (state unchanged).
Cell expected(C command, S state) {
  const Cell reject{false, state};
  switch (command) {
    case C::kNone:
      return {true, state};
    case C::kArm:
      return state == S::kIdle ? Cell{true, S::kArmed} : reject;
    case C::kDisarm:
      return state == S::kArmed ? Cell{true, S::kIdle} : reject;
    case C::kTakeOff:
      if (state == S::kIdle) {
        return {true, S::kArmed};  // arms; take-off follows the unlock
      }
      return state == S::kArmed ? Cell{true, S::kTakingOff} : reject;
    case C::kGoTo:
      return state == S::kHovering || state == S::kNavigating ? Cell{true, S::kNavigating} : reject;
    case C::kHold:
      return state == S::kTakingOff || state == S::kHovering || state == S::kNavigating
                 ? Cell{true, S::kHovering}
                 : reject;
    case C::kLand:
      return airborne(state) ? Cell{true, S::kLanding} : reject;
    case C::kStop:
      return {true, S::kEmergency};
    case C::kReset:
      return state == S::kEmergency ? Cell{true, S::kIdle} : reject;
  }
  return reject;
}

class StateTable : public ::testing::TestWithParam<S> {};

TEST_P(StateTable, EveryCommand) {
  const S state = GetParam();
  for (std::size_t k = 0; k < kCommandKindCount; ++k) {
    const auto kind = static_cast<C>(k);
    SCOPED_TRACE(std::string(to_string(state)) + " + " + to_string(kind));
    Rig rig;
    bring_to(rig, state);
    rig.events.clear();
    const StepOutput& out = rig.tick(command_of(kind));
    const Cell cell = expected(kind, state);
    EXPECT_EQ(out.state, cell.next) << to_string(out.state);
    if (kind == C::kNone) {
      EXPECT_EQ(rig.find(EventKind::kCommandAccepted), nullptr);
      EXPECT_EQ(rig.find(EventKind::kCommandRejected), nullptr);
      continue;
    }
    const Event* accepted = rig.find(EventKind::kCommandAccepted);
    const Event* rejected = rig.find(EventKind::kCommandRejected);
    if (cell.accepted) {
      ASSERT_NE(accepted, nullptr);
      EXPECT_EQ(rejected, nullptr);
      EXPECT_EQ(accepted->command, kind);
      EXPECT_EQ(accepted->command_id, 77U);
    } else {
      ASSERT_NE(rejected, nullptr);
      EXPECT_EQ(accepted, nullptr);
      EXPECT_EQ(rejected->reason, Reason::kNotInThisState) << to_string(rejected->reason);
      EXPECT_EQ(rejected->command_id, 77U);
    }
    if (cell.next != state) {
      const Event* changed = rig.find(EventKind::kStateChanged);
      ASSERT_NE(changed, nullptr);
      EXPECT_EQ(changed->from, state);
      EXPECT_EQ(changed->to, cell.next);
    }
  }
}

TEST_P(StateTable, PoseLost) {
  const S state = GetParam();
  Rig rig;
  bring_to(rig, state);
  rig.events.clear();
  rig.pose_enabled = false;  // the latest pose stops changing
  rig.run_for(0.15);
  ASSERT_NE(rig.find(EventKind::kFailsafeRaised, Reason::kPoseStale), nullptr);
  EXPECT_TRUE(rig.last.failsafes & failsafe_bit(Failsafe::kPoseStale));
  const S expected_state = airborne(state) ? S::kLanding : state;
  EXPECT_EQ(rig.last.state, expected_state) << to_string(rig.last.state);
  if (airborne(state) && state != S::kLanding) {
    const Event* e = rig.find(EventKind::kStateChanged, Reason::kPoseLost);
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->from, state);
  }
  if (airborne(state)) {
    // Controlled descent: level, below hover thrust, still streaming.
    EXPECT_EQ(rig.last.setpoint.kind, SetpointKind::kRpyt);
    EXPECT_EQ(rig.last.setpoint.attitude.roll_rad, 0.0);
    EXPECT_EQ(rig.last.setpoint.attitude.pitch_rad, 0.0);
    EXPECT_GT(rig.last.setpoint.thrust, 0);
  }
}

TEST_P(StateTable, GeofenceBreach) {
  const S state = GetParam();
  Rig rig;
  bring_to(rig, state);
  rig.events.clear();
  rig.plant.position_m.y() = 3.6;  // past y_max = 3.5
  rig.tick();
  ASSERT_NE(rig.find(EventKind::kFailsafeRaised, Reason::kGeofenceBreach), nullptr);
  const bool reacts = state == S::kTakingOff || state == S::kHovering || state == S::kNavigating;
  EXPECT_EQ(rig.last.state, reacts ? S::kHovering : state) << to_string(rig.last.state);
  if (reacts) {
    // Holds inside the fence, twice its margin in.
    EXPECT_NEAR(rig.last.telemetry.position_sp_m.y(), 3.3, 1e-9);
  }
}

TEST_P(StateTable, VisionLost) {
  const S state = GetParam();
  ControlParams params = testing::test_params();
  params.failsafe.vision_action = VisionLossAction::kHold;
  Rig rig(params);
  std::vector<pf::Feature> features(60, pf::Feature{.p_px = Vec2(100.0, 100.0), .inlier = true});
  std::size_t inliers = 60;
  rig.see([&](const Rig&) { return features; }, inliers);
  bring_to(rig, state);
  rig.run_for(0.5);  // vision recovered for long enough
  rig.events.clear();
  const S before = rig.last.state;
  inliers = 5;
  rig.run_for(0.2);
  ASSERT_NE(rig.find(EventKind::kFailsafeRaised, Reason::kVisionInliersLow), nullptr);
  EXPECT_TRUE(rig.last.failsafes & failsafe_bit(Failsafe::kVisionLost));
  // Vision matters to navigation only; it holds there, and nowhere does the state change.
  EXPECT_EQ(rig.last.state, before == S::kTakingOff ? rig.last.state : before);
  if (before == S::kNavigating) {
    // Holding where vision was lost (0.2 s ago at ≤ 0.3 m/s), not flying to the goal.
    EXPECT_NEAR(rig.last.telemetry.position_sp_m.x(), rig.plant.position_m.x(), 0.1);
    EXPECT_LT(rig.last.telemetry.position_sp_m.x(), 3.0);
  }
}

INSTANTIATE_TEST_SUITE_P(AllStates, StateTable, ::testing::ValuesIn(kStates),
                         [](const ::testing::TestParamInfo<S>& param) {
                           return std::string(to_string(param.param));
                         });

}  // namespace
}  // namespace fbpf::core::control
