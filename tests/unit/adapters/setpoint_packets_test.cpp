// The sign chain from the controller to the vehicle, through the bytes: control::Setpoint →
// adapter → CRTP packet → the firmware model's reading → the simulated vehicle.
#include "core/adapters/setpoint_packets.hpp"

#include <cmath>
#include <cstring>
#include <numbers>

#include <gtest/gtest.h>

#include "core/common/units.hpp"
#include "core/control/inner_loops.hpp"
#include "core/control/params.hpp"
#include "core/sim/crazyflie_firmware.hpp"
#include "core/sim/quadrotor.hpp"

namespace fbpf::core::adapters {
namespace {

// The i-th f32 of a packet's payload, from byte `offset`.
float wire_f32(const crtp::Packet& p, std::size_t offset) {
  float v = 0.0F;
  std::memcpy(&v, p.data.data() + offset, sizeof v);
  return v;
}

control::Setpoint rpyt(const control::AttitudeCommand& attitude, std::uint16_t thrust) {
  control::Setpoint sp;
  sp.kind = control::SetpointKind::kRpyt;
  sp.attitude = attitude;
  sp.thrust = thrust;
  return sp;
}

// A hovering vehicle whose firmware has been unlocked by a zero-thrust packet.
struct Flight {
  sim::CrazyflieFirmware firmware;
  sim::Quadrotor vehicle;
  std::int64_t t_ns = 0;

  explicit Flight(double yaw_rad = 0.0) : vehicle(make(yaw_rad)) { send(rpyt({}, 0)); }
  static sim::Quadrotor make(double yaw_rad) {
    sim::QuadrotorState s;
    s.position_m = {0.0, 0.0, 1.0};
    s.yaw_rad = yaw_rad;
    s.thrust_n = 0.032 * 9.81;
    return sim::Quadrotor::create({}, s).value();
  }
  void send(const control::Setpoint& sp) {
    // Named: a range-for over a temporary's view() would read it after its end (C++20).
    const TickPackets packets = setpoint_packets(sp, 12);
    for (const crtp::Packet& p : packets.view()) {
      firmware.receive(p, t_ns);
    }
  }
  // Streams `sp` at 100 Hz for `seconds`, the vehicle flying the firmware's setpoint.
  void fly(const control::Setpoint& sp, double seconds) {
    for (int i = 0; i < static_cast<int>(seconds * 100.0); ++i) {
      send(sp);
      for (int k = 0; k < 10; ++k) {
        const sim::FirmwareSetpoint f = firmware.setpoint(t_ns);
        vehicle.advance(f.mode == sim::FirmwareMode::kAttitude ? f.attitude : sim::AttitudeTarget{},
                        1e-3);
        t_ns += kNsPerMs;
      }
    }
  }
};

control::InnerLoopInput hover_input(double yaw_rad) {
  return {.velocity_sp_mps = Eigen::Vector2d::Zero(),
          .z_sp_m = 1.0,
          .vz_sp_mps = 0.0,
          .velocity_mps = Eigen::Vector3d::Zero(),
          .z_m = 1.0,
          .yaw_rad = yaw_rad,
          .yaw_sp_rad = yaw_rad,
          .dt_s = 0.01};
}

TEST(SetpointSigns, PositiveWorldXErrorAtYawZeroFliesPlusXThroughTheBytes) {
  control::InnerLoops loops(control::ControlParams{});
  control::InnerLoopInput in = hover_input(0.0);
  in.velocity_sp_mps = Eigen::Vector2d(0.3, 0.0);
  const control::InnerLoopOutput out = loops.update(in);
  const control::Setpoint sp = rpyt(out.attitude, out.thrust);
  const TickPackets packets = setpoint_packets(sp, 12);
  ASSERT_EQ(packets.count, 1U);
  const crtp::Packet& p = packets.packets[0];
  EXPECT_TRUE(p.is(crtp::Port::kCommander, 0));
  EXPECT_LT(wire_f32(p, 4), 0.0F) << "the wire pitch of a forward command is negative";
  EXPECT_NEAR(wire_f32(p, 0), 0.0F, 1e-5F);

  Flight flight;
  flight.fly(sp, 0.5);
  EXPECT_GT(flight.vehicle.state().velocity_mps.x(), 0.1);
  EXPECT_NEAR(flight.vehicle.state().velocity_mps.y(), 0.0, 1e-3);
}

TEST(SetpointSigns, WorldErrorAtYaw90RollsTheRightWay) {
  // At yaw 90° body x is world +y: a world +x error needs the right side down.
  const double yaw = std::numbers::pi / 2.0;
  control::InnerLoops loops(control::ControlParams{});
  control::InnerLoopInput in = hover_input(yaw);
  in.velocity_sp_mps = Eigen::Vector2d(0.3, 0.0);
  const control::InnerLoopOutput out = loops.update(in);
  const control::Setpoint sp = rpyt(out.attitude, out.thrust);
  EXPECT_GT(wire_f32(setpoint_packets(sp, 12).packets[0], 0), 0.0F);  // roll: right side down
  Flight flight(yaw);
  flight.fly(sp, 0.5);
  EXPECT_GT(flight.vehicle.state().velocity_mps.x(), 0.1);
  EXPECT_NEAR(flight.vehicle.state().velocity_mps.y(), 0.0, 0.01);
}

TEST(SetpointSigns, YawRateGoesOutClockwiseAndTheFirmwareTurnsItBack) {
  const control::Setpoint sp = rpyt({.yaw_rate_rad_s = 0.3}, 30000);
  const crtp::Packet p = setpoint_packets(sp, 12).packets[0];
  EXPECT_NEAR(wire_f32(p, 8), -0.3 * kRadToDeg, 1e-4) << "legacy yaw rate: clockwise positive";
  Flight flight;
  flight.send(sp);
  EXPECT_NEAR(flight.firmware.setpoint(flight.t_ns).attitude.yaw_rate_rad_s, 0.3, 1e-6);
  const control::Setpoint hover = rpyt({.yaw_rate_rad_s = 0.3}, flight.vehicle.hover_command());
  flight.fly(hover, 1.0);
  EXPECT_GT(flight.vehicle.state().yaw_rad, 0.2) << "counter-clockwise, as commanded";
}

TEST(SetpointSigns, LegacyFieldsAreTheDocumentedConversions) {
  const crtp::LegacySetpoint l =
      legacy_setpoint({.roll_rad = 0.1, .pitch_rad = 0.2, .yaw_rate_rad_s = 0.3}, 30000);
  EXPECT_NEAR(l.roll_right_down_deg, 0.1 * kRadToDeg, 1e-4);
  EXPECT_NEAR(l.pitch_nose_down_deg, 0.2 * kRadToDeg, 1e-4);
  EXPECT_NEAR(l.yaw_rate_cw_dps, -0.3 * kRadToDeg, 1e-4);
  EXPECT_EQ(l.thrust, 30000);
  const crtp::Packet p = crtp::encode_legacy_setpoint(l);
  EXPECT_EQ(wire_f32(p, 4), -l.pitch_nose_down_deg);  // the legacy frame's inverted pitch
}

control::Setpoint velocity(double yaw_rate_rad_s, bool with_pose) {
  control::Setpoint sp;
  sp.kind = control::SetpointKind::kVelocityWorld;
  sp.velocity = {.vx_mps = 0.5, .vy_mps = -0.25, .vz_mps = 0.1, .yaw_rate_rad_s = yaw_rate_rad_s};
  sp.pose.valid = with_pose;
  sp.pose.position_m = {1.0, 2.0, 0.5};
  sp.pose.q_world_body = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  return sp;
}

TEST(SetpointSigns, VelocityWorldYawSignPerProtocolVersion) {
  const control::Setpoint sp = velocity(0.5, false);
  const crtp::Packet v9 = setpoint_packets(sp, 9).packets[0];
  const crtp::Packet v8 = setpoint_packets(sp, 8).packets[0];
  ASSERT_TRUE(v9.is(crtp::Port::kGenericSetpoint, 0));
  EXPECT_EQ(v9.data[0], static_cast<std::uint8_t>(crtp::SetpointType::kVelocityWorld));
  EXPECT_EQ(v8.data[0], static_cast<std::uint8_t>(crtp::SetpointType::kVelocityWorldLegacy));
  EXPECT_NEAR(wire_f32(v9, 13), 0.5 * kRadToDeg, 1e-4);   // type 8: as is
  EXPECT_NEAR(wire_f32(v8, 13), -0.5 * kRadToDeg, 1e-4);  // type 1: negated
  for (int version : {8, 9, 12}) {
    sim::CrazyflieFirmware firmware({.protocol_version = version});
    firmware.receive(setpoint_packets(sp, version).packets[0], 0);
    const sim::FirmwareSetpoint f = firmware.setpoint(0);
    ASSERT_EQ(f.mode, sim::FirmwareMode::kVelocityWorld) << version;
    EXPECT_NEAR(f.yaw_rate_rad_s, 0.5, 1e-6) << "counter-clockwise on every version " << version;
    EXPECT_NEAR(f.velocity_mps.x(), 0.5, 1e-7);
    EXPECT_NEAR(f.velocity_mps.y(), -0.25, 1e-7);
  }
  // Type 8 to a firmware older than protocol 9 is an unknown type: the zero setpoint.
  sim::CrazyflieFirmware old({.protocol_version = 8});
  old.receive(v9, 0);
  EXPECT_EQ(old.setpoint(0).mode, sim::FirmwareMode::kOff);
}

TEST(SetpointPackets, VelocityModeStreamsTheFreshPoseAfterTheSetpoint) {
  const TickPackets with = setpoint_packets(velocity(0.0, true), 12);
  ASSERT_EQ(with.count, 2U);
  EXPECT_TRUE(with.packets[0].is(crtp::Port::kGenericSetpoint, 0));
  ASSERT_TRUE(with.packets[1].is(crtp::Port::kLocalization, 1));
  const auto pose = crtp::decode_external_pose(with.packets[1]);
  ASSERT_TRUE(pose);
  EXPECT_FLOAT_EQ(pose->position.x_m, 1.0F);
  EXPECT_FLOAT_EQ(pose->position.y_m, 2.0F);
  EXPECT_NEAR(pose->attitude.z, std::sin(0.25), 1e-6);  // x, y, z, w order
  EXPECT_NEAR(pose->attitude.w, std::cos(0.25), 1e-6);
  EXPECT_EQ(setpoint_packets(velocity(0.0, false), 12).count, 1U);
}

TEST(SetpointPackets, StopIsTheGenericStop) {
  control::Setpoint sp;
  sp.kind = control::SetpointKind::kStop;
  const TickPackets packets = setpoint_packets(sp, 12);
  ASSERT_EQ(packets.count, 1U);
  EXPECT_EQ(packets.packets[0], crtp::encode_stop_setpoint());
  sim::CrazyflieFirmware firmware;
  firmware.receive(packets.packets[0], 0);
  EXPECT_EQ(firmware.setpoint(0).mode, sim::FirmwareMode::kOff);
  EXPECT_EQ(firmware.counts().stop, 1U);
}

}  // namespace
}  // namespace fbpf::core::adapters
