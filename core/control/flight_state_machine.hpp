// The flight state machine of core/control/flight_state.hpp: commands, transitions, and the
// sub-states each state runs through (take-off pending, blind descent, geofence hold and
// landing, vision hold), reported as FlightSubState. It reads the failsafe monitors' verdicts
// and tells the output stage what to fly (Guidance); it owns the altitude reference ramp.
// Thread context: thread-bound (owned by one controller); no allocation.
#pragma once

#include <cstdint>
#include <utility>

#include <Eigen/Core>

#include "core/control/flight_state.hpp"
#include "core/control/params.hpp"

namespace fbpf::core::control {

struct Command;  // core/control/flight_controller.hpp

// A time in nanoseconds as the controller's seconds: ns * 1e-9 (the rounding the controller has
// always used; core::ns_to_seconds divides, which can differ in the last bit).
[[nodiscard]] inline double step_seconds(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-9;
}

// What the state machine reads each step.
struct Situation {
  std::int64_t t_ns = 0;                                 // the controller's time (never going back)
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // last accepted pose
  double yaw_rad = 0.0;
  bool pose_fresh = false;
  bool pose_lost = false;        // Failsafe::kPoseStale active
  bool vision_lost = false;      // Failsafe::kVisionLost active
  bool geofence_breach = false;  // Failsafe::kGeofence active
  bool battery_low = false;      // Failsafe::kBatteryLow active
  bool link_lost = false;        // Failsafe::kLinkLost active
  // A recent battery reading below the take-off voltage ([control.failsafe]).
  bool battery_below_takeoff = false;
  // The last commanded thrust was below half the hover thrust, or the thrust is not the host's
  // (velocity output mode): landing may have touched down on something.
  bool thrust_low = false;
};

enum class GuidanceKind : std::uint8_t {
  kMotorsOff,     // on the ground (or Emergency)
  kBlindDescent,  // no pose: the timed descent
  kHold,          // fly to `target_xy_m`
  kNavigate,      // the goal law and the field towards `target_xy_m`
};

// What the output stage flies this step.
struct Guidance {
  GuidanceKind kind = GuidanceKind::kMotorsOff;
  // kHold: the point held (hover, take-off, landing, vision hold); kNavigate: the goal.
  Eigen::Vector2d target_xy_m = Eigen::Vector2d::Zero();
  double z_sp_m = 0.0;     // ramped altitude setpoint
  double vz_sp_mps = 0.0;  // its rate
  double yaw_sp_rad = 0.0;
  // kBlindDescent: time since it started, and its accelerating phase.
  double blind_elapsed_s = 0.0;
  double blind_accel_s = 0.0;
};

class FlightStateMachine {
 public:
  explicit FlightStateMachine(const ControlParams& params);
  // In-flight tuning of the goal law (FlightController::retune, already validated).
  void set_goal(const GoalParams& goal) { params_.goal = goal; }

  // The first step's time starts the clock of the initial state.
  void start(std::int64_t t_ns);
  // One step: the operator command (kind kNone for none), then the transitions the situation
  // calls for. Events go to `events`, stamped with now.t_ns.
  void step(const Command& command, const Situation& now, EventList& events);
  // Ramps the altitude reference by dt_s and says what to fly.
  [[nodiscard]] Guidance guidance(const Situation& now, double dt_s);

  [[nodiscard]] FlightState state() const { return state_; }
  [[nodiscard]] FlightSubState sub_state() const;

  // Set when a take-off starts (the loops' integrators restart) and when a navigation starts
  // or resumes after a vision hold (the command shaper restarts); reading clears them.
  [[nodiscard]] bool take_loops_reset() { return std::exchange(loops_reset_, false); }
  [[nodiscard]] bool take_shaper_reset() { return std::exchange(shaper_reset_, false); }

 private:
  void push(const Event& e);
  void change_state(FlightState to, Reason reason);
  void reject(const Command& c, Reason reason);
  void accept(const Command& c);
  [[nodiscard]] bool height_ok(double z_m, double ground_m) const;
  void hold_here();
  void arm();
  void start_takeoff();
  void start_landing(Reason reason);
  void start_blind_descent();
  void handle(const Command& c);
  void handle_takeoff(const Command& c);
  void handle_goto(const Command& c);
  void conditions();
  void navigation_conditions();
  void landing_conditions(const Eigen::Vector3d& position);
  void ramp_z(double target, double speed, double dt_s);

  ControlParams params_;
  const Situation* now_ = nullptr;  // during step()
  EventList* events_ = nullptr;     // during step()
  std::int64_t t_ns_ = 0;

  FlightState state_ = FlightState::kIdle;
  std::int64_t state_since_ns_ = 0;
  double ground_z_m_ = 0.0;
  bool takeoff_pending_ = false;
  double takeoff_height_m_ = 0.0;                     // above ground
  Eigen::Vector3d hold_m_ = Eigen::Vector3d::Zero();  // target of hover / take-off / landing
  double z_sp_m_ = 0.0;                               // ramped altitude setpoint
  double vz_sp_mps_ = 0.0;                            // its rate
  double yaw_sp_rad_ = 0.0;
  Eigen::Vector2d goal_xy_m_ = Eigen::Vector2d::Zero();
  double goal_z_m_ = 0.0;
  bool loops_reset_ = false;
  bool shaper_reset_ = false;

  // FlightSubState::kVisionHold (VisionLossAction::kHold while navigating).
  struct VisionHold {
    bool active = false;
    std::int64_t since_ns = 0;
    Eigen::Vector3d at_m = Eigen::Vector3d::Zero();
  } vision_hold_;
  // kGeofenceHold then kGeofenceLanding: hover until land_ns, then land.
  struct GeofenceSequence {
    bool active = false;
    std::int64_t land_ns = 0;
  } geofence_;
  // kBlindDescent: the controlled descent without pose.
  struct BlindDescent {
    bool active = false;
    std::int64_t since_ns = 0;
    double accel_s = 0.0;      // duration of the accelerating phase
    double total_s = 0.0;      // then motors off
    bool was_landing = false;  // started during a landing: pose back resumes the landing
  } blind_;
  // Landing started by the battery or the link failsafe (kNone for any other landing).
  FlightSubState failsafe_landing_ = FlightSubState::kNone;
  // Landing: since when the vehicle has rested at settle_z_m (touchdown above the ground).
  struct Settle {
    bool active = false;
    std::int64_t since_ns = 0;
    double z_m = 0.0;
  } settle_;
};

}  // namespace fbpf::core::control
