// The Crazyflie firmware as the host reaches it over CRTP: it reads uplink packets the way the
// firmware's decoders do and holds the setpoint its stabilizer runs, watchdog included. The
// lockstep closed loop (core/sim/closed_loop.hpp) flies every controller setpoint through it;
// a simulated Crazyflie behind a live link can use it the same way.
//
// What it models (facts from the Bitcraze firmware sources; docs/crtp.md §3):
// - Legacy RPYT, port 3 ch 0 (src/modules/src/crtp_commander_rpyt.c): f32 roll, pitch, yaw rate
//   (deg, deg/s) and u16 thrust. The thrust is locked after boot until a packet with thrust 0
//   arrives; while locked, or below 1000, the thrust is 0; above it is capped at 60000. Roll is
//   taken as is (right side down); pitch goes into the stabilizer's legacy CF2 body frame,
//   where it is inverted (positive nose up); the yaw rate is negated ("legacy rate input is
//   inverted"). Default flight modes only (angle roll/pitch, rate yaw, X-mode).
// - Generic setpoints, port 7 ch 0 (crtp_commander_generic.c): stop (type 0) → the zero
//   setpoint, motors off; velocity_world type 8 (protocol ≥ 9, yaw rate as is) and the legacy
//   type 1 (yaw rate negated back). A type the firmware of `protocol_version` does not know gets
//   the zero setpoint, as the firmware does; a wrong payload length fails the firmware's ASSERT,
//   which resets it (modelled as a reboot: thrust locked, no setpoint). Other known types are
//   counted as unsupported and leave the setpoint as it was.
// - External pose, port 6 ch 1 type 8 (crtp_localization_service.c): kept for the estimator.
// - The setpoint watchdog (src/modules/src/supervisor.c, supervisor_state_machine.c;
//   commander.h COMMANDER_WDT_TIMEOUT_STABILIZE / _SHUTDOWN): a flying setpoint older than
//   500 ms levels out (roll = pitch = 0, yaw rate 0, thrust kept; velocity mode: no horizontal
//   velocity, no yaw rate); older than 2000 ms the supervisor locks the motors until reboot.
//   "Flying" here means the last setpoint drove the motors (the supervisor's is-flying test,
//   without its hysteresis).
// Not modelled: arming (auto-arm on the Crazyflie 2.x), the supervisor's tumble and landing
// states, the flight-mode parameters, the high-level commander, priorities.
// Angles come out with right-hand signs (core/control/setpoint.hpp), in radians.
// Thread context: thread-bound; no allocation.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "core/proto/crtp/packet.hpp"
#include "core/sim/quadrotor.hpp"

namespace fbpf::core::sim {

struct FirmwareOptions {
  int protocol_version = proto::crtp::kProtocolSupervisorPort;  // 12, firmware 2026.04 on
};

enum class FirmwareMode : std::uint8_t {
  kOff,            // motors off
  kAttitude,       // `attitude` (legacy RPYT)
  kVelocityWorld,  // `velocity_mps`, `yaw_rate_rad_s` for the onboard velocity controller
};

enum class SupervisorState : std::uint8_t {
  kIdle,      // no setpoint since boot, or the last one kept the motors off
  kFlying,    // a fresh setpoint drives the motors
  kLevelOut,  // the setpoint is older than 500 ms
  kLocked,    // older than 2000 ms while flying: motors off until reboot
};
[[nodiscard]] const char* to_string(SupervisorState state);

// The setpoint the stabilizer runs.
struct FirmwareSetpoint {
  FirmwareMode mode = FirmwareMode::kOff;
  AttitudeTarget attitude;  // kAttitude; thrust after the lock, dead band and cap
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  // kVelocityWorld, world frame
  double yaw_rate_rad_s = 0.0;                             // kVelocityWorld, counter-clockwise
};

// What the firmware read, by kind.
struct FirmwareCounts {
  std::uint64_t packets = 0;         // every packet received
  std::uint64_t rpyt = 0;            // legacy RPYT setpoints
  std::uint64_t velocity_world = 0;  // velocity_world setpoints (type 8, or 1 before protocol 9)
  std::uint64_t stop = 0;            // stop setpoints, and unknown types (the zero setpoint)
  std::uint64_t external_pose = 0;   // external poses
  std::uint64_t unsupported = 0;     // well-formed setpoint types this model does not fly
  std::uint64_t malformed = 0;       // wrong lengths (generic: a reset), unknown types
  std::uint64_t other = 0;           // packets for other ports or channels
  std::uint64_t resets = 0;          // reboots after a failed length ASSERT

  FirmwareCounts& operator+=(const FirmwareCounts& o);  // sums of several runs
};

class CrazyflieFirmware {
 public:
  explicit CrazyflieFirmware(const FirmwareOptions& options = {}) : options_(options) {}

  // Reads one uplink packet at `t_ns` (monotonic, the same clock as setpoint()).
  void receive(const proto::crtp::Packet& packet, std::int64_t t_ns);
  // The setpoint the stabilizer runs at `t_ns`, after the watchdog (which may latch the lock).
  [[nodiscard]] FirmwareSetpoint setpoint(std::int64_t t_ns);
  // As the firmware after power-up: thrust locked, no setpoint, not locked (counts are kept).
  void reboot();

  [[nodiscard]] SupervisorState state() const { return state_; }
  [[nodiscard]] bool thrust_locked() const { return thrust_locked_; }
  [[nodiscard]] const FirmwareCounts& counts() const { return counts_; }
  // The newest external pose; false when none has arrived since boot.
  [[nodiscard]] bool external_pose(proto::crtp::ExternalPose& out) const;

 private:
  void read_rpyt(const proto::crtp::Packet& packet, std::int64_t t_ns);
  void read_generic(const proto::crtp::Packet& packet, std::int64_t t_ns);
  void read_localization(const proto::crtp::Packet& packet);
  void accept(const FirmwareSetpoint& sp, std::int64_t t_ns);

  FirmwareOptions options_;
  FirmwareCounts counts_;
  FirmwareSetpoint current_;
  bool has_setpoint_ = false;
  std::int64_t setpoint_t_ns_ = 0;
  bool thrust_locked_ = true;
  SupervisorState state_ = SupervisorState::kIdle;
  bool has_pose_ = false;
  proto::crtp::ExternalPose pose_;
};

}  // namespace fbpf::core::sim
