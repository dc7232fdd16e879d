#include "core/adapters/setpoint_packets.hpp"

#include "core/common/units.hpp"

namespace fbpf::core::adapters {

crtp::LegacySetpoint legacy_setpoint(const control::AttitudeCommand& attitude,
                                     std::uint16_t thrust) {
  crtp::LegacySetpoint out;
  out.roll_right_down_deg = static_cast<float>(attitude.roll_rad / kDegToRad);
  out.pitch_nose_down_deg = static_cast<float>(attitude.pitch_rad / kDegToRad);
  out.yaw_rate_cw_dps = static_cast<float>(-attitude.yaw_rate_rad_s / kDegToRad);
  out.thrust = thrust;
  return out;
}

crtp::VelocityWorldSetpoint velocity_world(const control::VelocityCommand& velocity) {
  crtp::VelocityWorldSetpoint out;
  out.vx_mps = static_cast<float>(velocity.vx_mps);
  out.vy_mps = static_cast<float>(velocity.vy_mps);
  out.vz_mps = static_cast<float>(velocity.vz_mps);
  out.yaw_rate_ccw_dps = static_cast<float>(velocity.yaw_rate_rad_s / kDegToRad);
  return out;
}

crtp::ExternalPose external_pose(const control::PoseInput& pose) {
  crtp::ExternalPose out;
  out.position = {.x_m = static_cast<float>(pose.position_m.x()),
                  .y_m = static_cast<float>(pose.position_m.y()),
                  .z_m = static_cast<float>(pose.position_m.z())};
  out.attitude = {.x = static_cast<float>(pose.q_world_body.x()),
                  .y = static_cast<float>(pose.q_world_body.y()),
                  .z = static_cast<float>(pose.q_world_body.z()),
                  .w = static_cast<float>(pose.q_world_body.w())};
  return out;
}

TickPackets setpoint_packets(const control::Setpoint& sp, int protocol_version) {
  TickPackets out;
  switch (sp.kind) {
    case control::SetpointKind::kRpyt:
      out.packets[out.count++] =
          crtp::encode_legacy_setpoint(legacy_setpoint(sp.attitude, sp.thrust));
      break;
    case control::SetpointKind::kVelocityWorld:
      out.packets[out.count++] =
          crtp::encode_velocity_world(velocity_world(sp.velocity), protocol_version);
      if (sp.pose.valid) {
        out.packets[out.count++] = crtp::encode_external_pose(external_pose(sp.pose));
      }
      break;
    case control::SetpointKind::kStop:
      out.packets[out.count++] = crtp::encode_stop_setpoint();
      break;
  }
  return out;
}

}  // namespace fbpf::core::adapters
