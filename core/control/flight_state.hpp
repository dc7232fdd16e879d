// The flight state machine's vocabulary: states, commands, failsafes, events and their reasons.
// Every name has a fixed text (to_string) so that RT code reports with codes, never formatting.
// Thread context: plain data and pure functions, reentrant.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace fbpf::core::control {

// Idle → Armed (zero-thrust unlock) → TakingOff → Hovering ⇄ Navigating → Landing → Idle;
// Emergency from any state (motors off), left only by Reset.
enum class FlightState : std::uint8_t {
  kIdle,
  kArmed,
  kTakingOff,
  kHovering,
  kNavigating,
  kLanding,
  kEmergency,
};
constexpr std::size_t kFlightStateCount = 7;

// What a state is doing when the state alone does not say it (StepOutput::sub_state). Each
// belongs to one state; kNone everywhere else.
enum class FlightSubState : std::uint8_t {
  kNone,
  kTakeOffPending,   // Armed: a take-off waits for the zero-thrust unlock
  kBlindDescent,     // Landing without pose: level attitude, timed descent, then motors off
  kGeofenceHold,     // Hovering after a breach, inside the fence, until the landing starts
  kGeofenceLanding,  // Landing after the breach hover
  kVisionHold,       // Navigating, holding where vision was lost (VisionLossAction::kHold)
  kBatteryLanding,   // Landing because the battery is low (Failsafe::kBatteryLow)
  kLinkLostLanding,  // Landing because the radio link went silent (Failsafe::kLinkLost)
};
constexpr std::size_t kFlightSubStateCount = 8;

enum class CommandKind : std::uint8_t {
  kNone,     // no command this tick
  kArm,      // Idle → Armed: stream zero thrust (unlock)
  kDisarm,   // Armed → Idle
  kTakeOff,  // Idle/Armed → (Armed →) TakingOff to `height_m` (NaN: the default height)
  kGoTo,     // Hovering/Navigating → Navigating to (x, y) at `z_m` (NaN: the current height)
  kHold,     // TakingOff/Navigating → Hovering where the vehicle is
  kLand,     // airborne → Landing
  kStop,     // any → Emergency: motors off at once
  kReset,    // Emergency → Idle
};
constexpr std::size_t kCommandKindCount = 9;

// Active failsafes, a bit each in StepOutput::failsafes.
enum class Failsafe : std::uint8_t {
  kPoseStale,   // no fresh pose: controlled descent when airborne, no take-off
  kVisionLost,  // vision stale or localization lost (the rule): goal-only or hold
  kGeofence,    // outside the fence: hover, then land
  kBatteryLow,  // the firmware's pm.state says low power (or shutdown): land, no take-off
  kLinkLost,    // the radio link delivered nothing for link_lost: land (on reconnect)
};
constexpr std::size_t kFailsafeCount = 5;
[[nodiscard]] constexpr std::uint32_t failsafe_bit(Failsafe f) {
  return 1U << static_cast<unsigned>(f);
}

enum class EventKind : std::uint8_t {
  kStateChanged,     // from → to, for `reason`
  kCommandAccepted,  // `command`, `command_id`
  kCommandRejected,  // `command`, `command_id`, `reason` says why
  kFailsafeRaised,   // `failsafe`, `reason`
  kFailsafeCleared,  // `failsafe`
  kGoalReached,      // navigation ended inside the goal radius
  kStepGap,          // step() was called later than max_step_gap after the previous call
  kInputRejected,    // a pose or vision input was malformed (non-finite, time going back, future)
};

// Why something happened or was refused. Fixed texts in to_string().
enum class Reason : std::uint8_t {
  kNone,
  kCommand,              // an accepted command caused it
  kNotInThisState,       // the command is meaningless in the current state
  kPoseStale,            // needs a fresh pose
  kUnlockPending,        // take-off waits for the zero-thrust unlock
  kHeightOutOfRange,     // take-off / goal height below min_height or above the fence
  kGoalOutsideGeofence,  // goal outside the fence (less its margin)
  kGoalNotFinite,        // NaN or infinite coordinates
  kTakeoffComplete,      // reached the take-off height
  kTakeoffTimeout,       // take-off did not reach its height in time
  kGoalReached,
  kTouchdown,          // landed: motors off
  kLandTimeout,        // landing took longer than land_timeout: motors off
  kArmTimeout,         // armed too long without take-off
  kPoseLost,           // pose stale while airborne: controlled descent
  kPoseRecovered,      // pose back during the descent: hover
  kBlindDescentDone,   // controlled descent without pose finished: motors off
  kVisionStale,        // no vision result for vision_stale
  kVisionInliersLow,   // the localization rule: too few inliers for too many frames
  kVisionHoldTimeout,  // held for vision too long: land
  kGeofenceBreach,
  kGeofenceLand,         // the hover after a breach is over: land
  kNonFinite,            // an input carried NaN or infinity
  kTimeWentBack,         // an input's stamp (or t) went backwards
  kFromFuture,           // a pose stamped more than 20 ms after the controller's time
  kBatteryLow,           // pm.state low power or shutdown: land; take-off refused
  kBatteryBelowTakeoff,  // take-off refused: pm.vbat below min_takeoff_voltage
  kLinkLost,             // nothing delivered over the radio link for link_lost: land
  kLinkRecovered,        // the link delivers again (the landing goes on)
};

struct Event {
  EventKind kind = EventKind::kStateChanged;
  Reason reason = Reason::kNone;
  FlightState from = FlightState::kIdle;
  FlightState to = FlightState::kIdle;
  CommandKind command = CommandKind::kNone;
  std::uint32_t command_id = 0;
  Failsafe failsafe = Failsafe::kPoseStale;
  std::int64_t t_ns = 0;
};

// A fixed-capacity list: no allocation. Pushing into a full list counts the overflow.
class EventList {
 public:
  static constexpr std::size_t kCapacity = 16;
  void clear() {
    size_ = 0;
    dropped_ = 0;
  }
  void push(const Event& event) {
    if (size_ < kCapacity) {
      events_[size_++] = event;
    } else {
      ++dropped_;
    }
  }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  [[nodiscard]] std::size_t dropped() const { return dropped_; }
  [[nodiscard]] const Event& operator[](std::size_t i) const { return events_[i]; }
  [[nodiscard]] const Event* begin() const { return events_.data(); }
  [[nodiscard]] const Event* end() const { return events_.data() + size_; }

 private:
  std::array<Event, kCapacity> events_{};
  std::size_t size_ = 0;
  std::size_t dropped_ = 0;
};

[[nodiscard]] const char* to_string(FlightState state);
[[nodiscard]] const char* to_string(FlightSubState sub_state);
[[nodiscard]] const char* to_string(CommandKind command);
[[nodiscard]] const char* to_string(Failsafe failsafe);
[[nodiscard]] const char* to_string(EventKind kind);
[[nodiscard]] const char* to_string(Reason reason);

// True in the states where the motors carry the vehicle.
[[nodiscard]] constexpr bool airborne(FlightState state) {
  return state == FlightState::kTakingOff || state == FlightState::kHovering ||
         state == FlightState::kNavigating || state == FlightState::kLanding;
}

}  // namespace fbpf::core::control
