#include "core/sim/crazyflie_firmware.hpp"

#include <algorithm>

#include "core/common/units.hpp"

namespace fbpf::core::sim {

namespace crtp = proto::crtp;

namespace {

// crtp_commander_rpyt.c MIN_THRUST / MAX_THRUST.
constexpr std::uint16_t kMinThrust = 1000;
constexpr std::uint16_t kMaxThrust = 60000;
// commander.h COMMANDER_WDT_TIMEOUT_STABILIZE / COMMANDER_WDT_TIMEOUT_SHUTDOWN.
constexpr std::int64_t kLevelOutNs = 500 * kNsPerMs;
constexpr std::int64_t kShutdownNs = 2000 * kNsPerMs;
// The legacy RPYT payload: 3 × f32 + u16 (the firmware reads it without a length check).
constexpr std::size_t kRpytBytes = 14;
constexpr std::uint8_t kSetpointChannel = 0;
constexpr std::uint8_t kExtPoseChannel = 1;
constexpr std::uint8_t kExtPoseType = 8;

bool drives_motors(const FirmwareSetpoint& sp) {
  return sp.mode == FirmwareMode::kVelocityWorld ||
         (sp.mode == FirmwareMode::kAttitude && sp.attitude.thrust > 0);
}

// Whether the firmware of `protocol` knows the generic type (crtp_commander_generic.c; the
// new-yaw types came with protocol 9, manual with 10).
bool known_to(crtp::SetpointType type, int protocol) {
  switch (type) {
    case crtp::SetpointType::kVelocityWorld:
    case crtp::SetpointType::kZDistance:
    case crtp::SetpointType::kHover:
      return protocol >= crtp::kProtocolNewYawTypes;
    case crtp::SetpointType::kManual:
      return protocol >= crtp::kProtocolManualSetpoint;
    default:
      return true;
  }
}

}  // namespace

FirmwareCounts& FirmwareCounts::operator+=(const FirmwareCounts& o) {
  packets += o.packets;
  rpyt += o.rpyt;
  velocity_world += o.velocity_world;
  stop += o.stop;
  external_pose += o.external_pose;
  unsupported += o.unsupported;
  malformed += o.malformed;
  other += o.other;
  resets += o.resets;
  return *this;
}

const char* to_string(SupervisorState state) {
  switch (state) {
    case SupervisorState::kIdle:
      return "idle";
    case SupervisorState::kFlying:
      return "flying";
    case SupervisorState::kLevelOut:
      return "level out";
    case SupervisorState::kLocked:
      return "locked";
  }
  return "?";
}

void CrazyflieFirmware::receive(const crtp::Packet& packet, std::int64_t t_ns) {
  ++counts_.packets;
  if (packet.is(crtp::Port::kCommander, kSetpointChannel)) {
    read_rpyt(packet, t_ns);
  } else if (packet.is(crtp::Port::kGenericSetpoint, kSetpointChannel)) {
    read_generic(packet, t_ns);
  } else if (packet.port() == crtp::Port::kLocalization) {
    read_localization(packet);
  } else {
    ++counts_.other;
  }
}

void CrazyflieFirmware::read_rpyt(const crtp::Packet& packet, std::int64_t t_ns) {
  if (packet.size != kRpytBytes) {
    // The firmware would read whatever the buffer holds; the model refuses to guess.
    ++counts_.malformed;
    return;
  }
  crtp::PayloadReader r(packet.payload());
  const float roll_deg = r.f32();   // attitude.roll: right side down
  const float pitch_deg = r.f32();  // attitude.pitch, legacy CF2 frame: positive nose up
  const float yaw_deg_s = r.f32();  // negated: attitudeRate.yaw counter-clockwise
  const std::uint16_t thrust = r.u16();
  if (thrust == 0) {
    thrust_locked_ = false;
  }
  FirmwareSetpoint sp;
  sp.mode = FirmwareMode::kAttitude;
  sp.attitude.roll_rad = static_cast<double>(roll_deg) * kDegToRad;
  sp.attitude.pitch_rad = -static_cast<double>(pitch_deg) * kDegToRad;
  sp.attitude.yaw_rate_rad_s = -static_cast<double>(yaw_deg_s) * kDegToRad;
  sp.attitude.thrust =
      thrust_locked_ || thrust < kMinThrust ? std::uint16_t{0} : std::min(thrust, kMaxThrust);
  ++counts_.rpyt;
  accept(sp, t_ns);
}

void CrazyflieFirmware::read_generic(const crtp::Packet& packet, std::int64_t t_ns) {
  const auto decoded = crtp::decode_generic_setpoint(packet);
  const bool unknown = (!decoded && decoded.error() == crtp::DecodeError::kWrongType) ||
                       (decoded && !known_to(decoded->type, options_.protocol_version));
  if (unknown || (!decoded && decoded.error() == crtp::DecodeError::kEmpty)) {
    // An unknown type: the decoder's zeroed setpoint is still submitted (motors stop).
    ++counts_.malformed;
    ++counts_.stop;
    accept(FirmwareSetpoint{}, t_ns);
    return;
  }
  if (!decoded) {
    // A wrong length fails the decoder's ASSERT: the firmware resets.
    ++counts_.malformed;
    ++counts_.resets;
    reboot();
    return;
  }
  switch (decoded->type) {
    case crtp::SetpointType::kStop:
      ++counts_.stop;
      accept(FirmwareSetpoint{}, t_ns);
      return;
    case crtp::SetpointType::kVelocityWorld:
    case crtp::SetpointType::kVelocityWorldLegacy: {
      // decode_generic_setpoint turns the legacy type's yaw rate back to counter-clockwise, as
      // the firmware's decoder negates it.
      FirmwareSetpoint sp;
      sp.mode = FirmwareMode::kVelocityWorld;
      sp.velocity_mps = {decoded->values[0], decoded->values[1], decoded->values[2]};
      sp.yaw_rate_rad_s = static_cast<double>(decoded->values[3]) * kDegToRad;
      ++counts_.velocity_world;
      accept(sp, t_ns);
      return;
    }
    default:
      ++counts_.unsupported;
      return;
  }
}

void CrazyflieFirmware::read_localization(const crtp::Packet& packet) {
  if (!packet.is(crtp::Port::kLocalization, kExtPoseChannel) || packet.size == 0 ||
      packet.data[0] != kExtPoseType) {
    ++counts_.other;
    return;
  }
  const auto pose = crtp::decode_external_pose(packet);
  if (!pose) {
    ++counts_.malformed;
    return;
  }
  pose_ = *pose;
  has_pose_ = true;
  ++counts_.external_pose;
}

void CrazyflieFirmware::accept(const FirmwareSetpoint& sp, std::int64_t t_ns) {
  current_ = sp;
  has_setpoint_ = true;
  setpoint_t_ns_ = t_ns;
  if (state_ != SupervisorState::kLocked) {
    state_ = drives_motors(sp) ? SupervisorState::kFlying : SupervisorState::kIdle;
  }
}

FirmwareSetpoint CrazyflieFirmware::setpoint(std::int64_t t_ns) {
  if (state_ == SupervisorState::kLocked || !has_setpoint_) {
    return {};
  }
  if (state_ == SupervisorState::kIdle) {
    return current_;  // motors off or idle: the watchdog has nothing to catch
  }
  const std::int64_t age = t_ns - setpoint_t_ns_;
  if (age > kShutdownNs) {
    state_ = SupervisorState::kLocked;
    return {};
  }
  if (age > kLevelOutNs) {
    state_ = SupervisorState::kLevelOut;
    FirmwareSetpoint level = current_;
    level.attitude.roll_rad = 0.0;
    level.attitude.pitch_rad = 0.0;
    level.attitude.yaw_rate_rad_s = 0.0;
    level.velocity_mps.x() = 0.0;
    level.velocity_mps.y() = 0.0;
    level.yaw_rate_rad_s = 0.0;
    return level;
  }
  state_ = SupervisorState::kFlying;
  return current_;
}

void CrazyflieFirmware::reboot() {
  current_ = {};
  has_setpoint_ = false;
  setpoint_t_ns_ = 0;
  thrust_locked_ = true;
  state_ = SupervisorState::kIdle;
  has_pose_ = false;
}

bool CrazyflieFirmware::external_pose(crtp::ExternalPose& out) const {
  if (has_pose_) {
    out = pose_;
  }
  return has_pose_;
}

}  // namespace fbpf::core::sim
