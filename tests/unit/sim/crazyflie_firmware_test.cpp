// The firmware model reads packets the way the Crazyflie does (crtp_commander_rpyt.c,
// crtp_commander_generic.c, crtp_localization_service.c, the supervisor's watchdog).
#include "core/sim/crazyflie_firmware.hpp"

#include <gtest/gtest.h>

#include "core/common/units.hpp"

namespace fbpf::core::sim {
namespace {

namespace crtp = proto::crtp;

crtp::Packet rpyt(std::uint16_t thrust, float roll = 0.0F, float pitch_nose_down = 0.0F,
                  float yaw_cw = 0.0F) {
  return crtp::encode_legacy_setpoint({.roll_right_down_deg = roll,
                                       .pitch_nose_down_deg = pitch_nose_down,
                                       .yaw_rate_cw_dps = yaw_cw,
                                       .thrust = thrust});
}

TEST(CrazyflieFirmware, ThrustStaysLockedUntilAZeroThrustPacket) {
  CrazyflieFirmware fw;
  EXPECT_TRUE(fw.thrust_locked());
  fw.receive(rpyt(30000), 0);
  EXPECT_EQ(fw.setpoint(0).attitude.thrust, 0);
  EXPECT_EQ(fw.state(), SupervisorState::kIdle);
  fw.receive(rpyt(0), kNsPerMs);
  EXPECT_FALSE(fw.thrust_locked());
  fw.receive(rpyt(30000), 2 * kNsPerMs);
  EXPECT_EQ(fw.setpoint(2 * kNsPerMs).attitude.thrust, 30000);
  EXPECT_EQ(fw.state(), SupervisorState::kFlying);
  fw.reboot();
  fw.receive(rpyt(30000), 3 * kNsPerMs);
  EXPECT_EQ(fw.setpoint(3 * kNsPerMs).attitude.thrust, 0) << "locked again after boot";
}

TEST(CrazyflieFirmware, DeadBandAndCap) {
  CrazyflieFirmware fw;
  fw.receive(rpyt(0), 0);
  fw.receive(rpyt(999), 0);
  EXPECT_EQ(fw.setpoint(0).attitude.thrust, 0);
  fw.receive(rpyt(1000), 0);
  EXPECT_EQ(fw.setpoint(0).attitude.thrust, 1000);
  fw.receive(rpyt(65535), 0);
  EXPECT_EQ(fw.setpoint(0).attitude.thrust, 60000);
}

TEST(CrazyflieFirmware, LegacyPitchFrameAndYawNegation) {
  CrazyflieFirmware fw;
  fw.receive(rpyt(0), 0);
  // Host fields: roll right side down, pitch nose down (sent negated), yaw rate clockwise.
  fw.receive(rpyt(20000, 2.0F, 3.0F, 10.0F), 0);
  const FirmwareSetpoint sp = fw.setpoint(0);
  ASSERT_EQ(sp.mode, FirmwareMode::kAttitude);
  EXPECT_NEAR(sp.attitude.roll_rad, 2.0 * kDegToRad, 1e-7);
  EXPECT_NEAR(sp.attitude.pitch_rad, 3.0 * kDegToRad, 1e-7) << "nose down, right-hand";
  EXPECT_NEAR(sp.attitude.yaw_rate_rad_s, -10.0 * kDegToRad, 1e-7) << "clockwise";
  EXPECT_EQ(fw.counts().rpyt, 2U);
}

TEST(CrazyflieFirmware, WatchdogLevelsOutThenLocks) {
  CrazyflieFirmware fw;
  fw.receive(rpyt(0), 0);
  fw.receive(rpyt(30000, 5.0F, 5.0F, 5.0F), 0);
  EXPECT_EQ(fw.setpoint(500 * kNsPerMs).attitude.roll_rad, static_cast<double>(5.0F) * kDegToRad);
  EXPECT_EQ(fw.state(), SupervisorState::kFlying);
  const FirmwareSetpoint level = fw.setpoint(501 * kNsPerMs);
  EXPECT_EQ(fw.state(), SupervisorState::kLevelOut);
  EXPECT_EQ(level.attitude.roll_rad, 0.0);
  EXPECT_EQ(level.attitude.pitch_rad, 0.0);
  EXPECT_EQ(level.attitude.yaw_rate_rad_s, 0.0);
  EXPECT_EQ(level.attitude.thrust, 30000) << "thrust kept while levelling out";
  EXPECT_EQ(fw.setpoint(2000 * kNsPerMs).mode, FirmwareMode::kAttitude);
  EXPECT_EQ(fw.setpoint(2001 * kNsPerMs).mode, FirmwareMode::kOff);
  EXPECT_EQ(fw.state(), SupervisorState::kLocked);
  fw.receive(rpyt(30000), 2002 * kNsPerMs);
  EXPECT_EQ(fw.setpoint(2002 * kNsPerMs).mode, FirmwareMode::kOff) << "locked until reboot";
  fw.reboot();
  fw.receive(rpyt(0), 0);
  fw.receive(rpyt(30000), 0);
  EXPECT_EQ(fw.setpoint(0).attitude.thrust, 30000);
}

TEST(CrazyflieFirmware, NoLockWhileTheMotorsAreOff) {
  CrazyflieFirmware fw;
  fw.receive(rpyt(0), 0);
  EXPECT_EQ(fw.setpoint(10 * kNsPerS).mode, FirmwareMode::kAttitude);
  EXPECT_EQ(fw.state(), SupervisorState::kIdle);
}

TEST(CrazyflieFirmware, FreshSetpointsEndTheLevelOut) {
  CrazyflieFirmware fw;
  fw.receive(rpyt(0), 0);
  fw.receive(rpyt(30000, 1.0F), 0);
  (void)fw.setpoint(600 * kNsPerMs);
  EXPECT_EQ(fw.state(), SupervisorState::kLevelOut);
  fw.receive(rpyt(30000, 1.0F), 700 * kNsPerMs);
  EXPECT_NEAR(fw.setpoint(700 * kNsPerMs).attitude.roll_rad, kDegToRad, 1e-7);
  EXPECT_EQ(fw.state(), SupervisorState::kFlying);
}

TEST(CrazyflieFirmware, GenericStopUnknownTypeAndBadLength) {
  CrazyflieFirmware fw;
  fw.receive(rpyt(0), 0);
  fw.receive(crtp::encode_velocity_world({.vx_mps = 1.0F}, 12), 0);
  EXPECT_EQ(fw.setpoint(0).mode, FirmwareMode::kVelocityWorld);
  fw.receive(crtp::encode_stop_setpoint(), 0);
  EXPECT_EQ(fw.setpoint(0).mode, FirmwareMode::kOff);
  // An unknown type: the zeroed setpoint is submitted.
  fw.receive(crtp::encode_velocity_world({.vx_mps = 1.0F}, 12), 0);
  crtp::Packet unknown = crtp::encode_stop_setpoint();
  unknown.data[0] = 0x42;
  fw.receive(unknown, 0);
  EXPECT_EQ(fw.setpoint(0).mode, FirmwareMode::kOff);
  // A wrong length fails the firmware's ASSERT: it resets (thrust locked again).
  crtp::Packet short_velocity = crtp::encode_velocity_world({.vx_mps = 1.0F}, 12);
  short_velocity.size = 10;
  fw.receive(short_velocity, 0);
  EXPECT_EQ(fw.counts().resets, 1U);
  EXPECT_TRUE(fw.thrust_locked());
  EXPECT_EQ(fw.counts().malformed, 2U);
  // A type this model does not fly leaves the setpoint as it was.
  fw.receive(rpyt(0), 0);
  fw.receive(crtp::encode_position({.x_m = 1.0F}), 0);
  EXPECT_EQ(fw.counts().unsupported, 1U);
  EXPECT_EQ(fw.setpoint(0).mode, FirmwareMode::kAttitude);
}

TEST(CrazyflieFirmware, ExternalPoseAndOtherPorts) {
  CrazyflieFirmware fw;
  crtp::ExternalPose out;
  EXPECT_FALSE(fw.external_pose(out));
  fw.receive(crtp::encode_external_pose({{1.0F, 2.0F, 0.5F}, {0.0F, 0.0F, 0.0F, 1.0F}}), 0);
  ASSERT_TRUE(fw.external_pose(out));
  EXPECT_EQ(out.position.y_m, 2.0F);
  EXPECT_EQ(fw.counts().external_pose, 1U);
  fw.receive(crtp::encode_external_position({1.0F, 2.0F, 3.0F}), 0);
  fw.receive(crtp::null_packet(), 0);
  EXPECT_EQ(fw.counts().other, 2U);
  EXPECT_EQ(fw.counts().packets, 3U);
  EXPECT_EQ(fw.setpoint(0).mode, FirmwareMode::kOff) << "no setpoint yet";
}

}  // namespace
}  // namespace fbpf::core::sim
