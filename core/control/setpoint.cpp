#include "core/control/setpoint.hpp"

#include "core/control/params.hpp"

namespace fbpf::core::control {

RpytSetpoint to_rpyt(const AttitudeCommand& attitude, std::uint16_t thrust) {
  RpytSetpoint out;
  out.roll_deg = static_cast<float>(attitude.roll_rad / kDegToRad);
  out.pitch_deg = static_cast<float>(-attitude.pitch_rad / kDegToRad);          // legacy: inverted
  out.yaw_rate_dps = static_cast<float>(-attitude.yaw_rate_rad_s / kDegToRad);  // negated
  out.thrust = thrust;
  return out;
}

AttitudeCommand from_rpyt(const RpytSetpoint& rpyt) {
  AttitudeCommand out;
  out.roll_rad = static_cast<double>(rpyt.roll_deg) * kDegToRad;
  out.pitch_rad = -static_cast<double>(rpyt.pitch_deg) * kDegToRad;
  out.yaw_rate_rad_s = -static_cast<double>(rpyt.yaw_rate_dps) * kDegToRad;
  return out;
}

}  // namespace fbpf::core::control
