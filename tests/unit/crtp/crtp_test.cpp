// Encoders against byte-exact vectors written from the firmware's documented layouts
// (docs/crtp.md §3; little-endian IEEE-754 floats), and encode/decode round trips.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "core/proto/crtp/packet.hpp"
#include "core/proto/crtp/quaternion.hpp"
#include "core/proto/crtp/service.hpp"

namespace crtp = fbpf::core::proto::crtp;

namespace {

std::vector<std::uint8_t> frame(const crtp::Packet& p) {
  std::vector<std::uint8_t> out(p.frame_size());
  p.write_frame(out);
  return out;
}

using Bytes = std::vector<std::uint8_t>;

// Little-endian float bytes used below: 1.0 = 00 00 80 3F, -1.0 = 00 00 80 BF, 2.0 = 00 00 00 40,
// -2.0 = 00 00 00 C0, 0.5 = 00 00 00 3F, -0.5 = 00 00 00 BF, 0.25 = 00 00 80 3E.
#define F_1 0x00, 0x00, 0x80, 0x3F
#define F_M1 0x00, 0x00, 0x80, 0xBF
#define F_2 0x00, 0x00, 0x00, 0x40
#define F_M2 0x00, 0x00, 0x00, 0xC0
#define F_HALF 0x00, 0x00, 0x00, 0x3F
#define F_MHALF 0x00, 0x00, 0x00, 0xBF
#define F_QUARTER 0x00, 0x00, 0x80, 0x3E
#define F_0 0x00, 0x00, 0x00, 0x00

}  // namespace

TEST(CrtpHeader, PortChannelAndLinkBits) {
  EXPECT_EQ(crtp::make_header(crtp::Port::kCommander, 0), 0x3C);
  EXPECT_EQ(crtp::make_header(crtp::Port::kGenericSetpoint, 1), 0x7D);
  EXPECT_EQ(crtp::make_header(crtp::Port::kLink, 3), 0xFF);
  EXPECT_EQ(crtp::make_header(crtp::Port::kPlatform, 1), 0xDD);
  crtp::Packet p;
  p.header = 0xD1;  // link bits 00: still 13:1
  EXPECT_TRUE(p.is(crtp::Port::kPlatform, 1));
  EXPECT_TRUE(crtp::is_null_header(0xF3));
  EXPECT_TRUE(crtp::is_null_header(0xF7));
  EXPECT_FALSE(crtp::is_null_header(0xFC));
  EXPECT_EQ(frame(crtp::null_packet()), Bytes{0xFF});
}

TEST(CrtpHeader, FrameLimits) {
  EXPECT_EQ(crtp::packet_from_frame({}).error(), crtp::DecodeError::kEmpty);
  Bytes max(31, 0xAB);
  auto p = crtp::packet_from_frame(max);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->size, 30);
  Bytes over(32, 0xAB);
  EXPECT_EQ(crtp::packet_from_frame(over).error(), crtp::DecodeError::kOversize);
  EXPECT_EQ(frame(*p), max);
}

TEST(CrtpLegacySetpoint, BytesAndSigns) {
  // Pitch goes out negated (legacy frame), yaw rate as given (the firmware negates it).
  const auto p = crtp::encode_legacy_setpoint({.roll_right_down_deg = 1.0F,
                                               .pitch_nose_down_deg = 2.0F,
                                               .yaw_rate_cw_dps = 0.5F,
                                               .thrust = 0x1234});
  EXPECT_EQ(frame(p), (Bytes{0x3C, F_1, F_M2, F_HALF, 0x34, 0x12}));
  EXPECT_EQ(p.size, 14);
  auto back = crtp::decode_legacy_setpoint(p);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->pitch_nose_down_deg, 2.0F);
  EXPECT_EQ(back->thrust, 0x1234);
}

TEST(CrtpGenericSetpoint, StopAndNotifyStop) {
  EXPECT_EQ(frame(crtp::encode_stop_setpoint()), (Bytes{0x7C, 0x00}));
  EXPECT_EQ(frame(crtp::encode_notify_setpoints_stop(1000)),
            (Bytes{0x7D, 0x00, 0xE8, 0x03, 0x00, 0x00}));
}

TEST(CrtpGenericSetpoint, HoverYawSignPerProtocol) {
  const crtp::HoverSetpoint h{
      .vx_mps = 1.0F, .vy_mps = -1.0F, .yaw_rate_ccw_dps = 0.5F, .z_m = 0.25F};
  // Protocol >= 9: type 10, yaw as-is.
  EXPECT_EQ(frame(crtp::encode_hover(h, 9)), (Bytes{0x7C, 0x0A, F_1, F_M1, F_HALF, F_QUARTER}));
  // Protocol 8: legacy type 5 with the yaw rate negated (the firmware negates it back).
  EXPECT_EQ(frame(crtp::encode_hover(h, 8)), (Bytes{0x7C, 0x05, F_1, F_M1, F_MHALF, F_QUARTER}));
  for (int version : {8, 12}) {
    auto back = crtp::decode_generic_setpoint(crtp::encode_hover(h, version));
    ASSERT_TRUE(back);
    EXPECT_EQ(back->values[2], 0.5F) << "decoded yaw is counter-clockwise whatever the type";
    EXPECT_EQ(crtp::encode_hover(h, version).size, 17);
  }
}

TEST(CrtpGenericSetpoint, VelocityWorldYawIsTheFourthFloat) {
  const crtp::VelocityWorldSetpoint v{
      .vx_mps = 1.0F, .vy_mps = 2.0F, .vz_mps = -1.0F, .yaw_rate_ccw_dps = 0.5F};
  EXPECT_EQ(frame(crtp::encode_velocity_world(v, 10)), (Bytes{0x7C, 0x08, F_1, F_2, F_M1, F_HALF}));
  EXPECT_EQ(frame(crtp::encode_velocity_world(v, 8)), (Bytes{0x7C, 0x01, F_1, F_2, F_M1, F_MHALF}));
  auto back = crtp::decode_generic_setpoint(crtp::encode_velocity_world(v, 8));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->values[3], 0.5F);
  EXPECT_EQ(back->values[2], -1.0F);
}

TEST(CrtpGenericSetpoint, ZDistanceKeepsPitchAsOnTheWire) {
  const crtp::ZDistanceSetpoint z{
      .roll_deg = 1.0F, .pitch_deg = 2.0F, .yaw_rate_ccw_dps = 0.5F, .z_m = 0.25F};
  EXPECT_EQ(frame(crtp::encode_zdistance(z, 9)), (Bytes{0x7C, 0x09, F_1, F_2, F_HALF, F_QUARTER}));
  EXPECT_EQ(frame(crtp::encode_zdistance(z, 8)), (Bytes{0x7C, 0x02, F_1, F_2, F_MHALF, F_QUARTER}));
}

TEST(CrtpGenericSetpoint, PositionAndManual) {
  EXPECT_EQ(frame(crtp::encode_position({.x_m = 1.0F, .y_m = -1.0F, .z_m = 0.5F, .yaw_deg = 2.0F})),
            (Bytes{0x7C, 0x07, F_1, F_M1, F_HALF, F_2}));
  const auto m = crtp::encode_manual({.roll_deg = 1.0F,
                                      .pitch_deg = -2.0F,
                                      .yaw_rate_ccw_dps = 0.5F,
                                      .thrust = 40000,
                                      .rate_mode = true});
  EXPECT_EQ(frame(m), (Bytes{0x7C, 0x0B, F_1, F_M2, F_HALF, 0x40, 0x9C, 0x01}));
  EXPECT_EQ(m.size, 1 + crtp::kManualPayloadBytes);
  auto back = crtp::decode_generic_setpoint(m);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->thrust, 40000);
  EXPECT_TRUE(back->rate_mode);
}

TEST(CrtpGenericSetpoint, FullStateScalesAndSaturates) {
  crtp::FullStateSetpoint s;
  s.position_m = {1.0F, -0.5F, 0.25F};
  s.velocity_mps = {0.0F, 0.0F, 40.0F};  // 40000 mm/s saturates at 32767
  s.attitude = {0.0F, 0.0F, 0.0F, 1.0F};
  s.body_rate_radps = {0.1F, -0.2F, 1.0F};
  const auto p = crtp::encode_full_state(s);
  EXPECT_EQ(frame(p), (Bytes{0x7C, 0x06, 0xE8, 0x03, 0x0C, 0xFE, 0xFA, 0x00,  // mm
                             0x00, 0x00, 0x00, 0x00, 0xFF, 0x7F,              // mm/s
                             0x00, 0x00, 0x00, 0x00, 0x00, 0x00,              // mm/s²
                             0x00, 0x00, 0x00, 0xC0,                          // identity, index 3
                             0x64, 0x00, 0x38, 0xFF, 0xE8, 0x03}));           // mrad/s
  EXPECT_EQ(p.size, 1 + crtp::kFullStatePayloadBytes);
  auto back = crtp::decode_generic_setpoint(p);
  ASSERT_TRUE(back);
  EXPECT_FLOAT_EQ(back->full_state.position_m[1], -0.5F);
  EXPECT_FLOAT_EQ(back->full_state.body_rate_radps[2], 1.0F);
  EXPECT_FLOAT_EQ(back->full_state.attitude.w, 1.0F);
}

TEST(CrtpGenericSetpoint, DecoderDemandsExactLengths) {
  // Every known type with every length: only the firmware's exact length decodes.
  const std::uint8_t types[] = {0, 1, 2, 5, 6, 7, 8, 9, 10, 11};
  const std::size_t lengths[] = {0, 16, 16, 16, 28, 16, 16, 16, 16, 15};
  for (std::size_t t = 0; t < std::size(types); ++t) {
    for (std::size_t n = 0; n <= crtp::kMaxDataBytes - 1; ++n) {
      crtp::Packet p;
      p.header = 0x7C;
      p.size = static_cast<std::uint8_t>(n + 1);
      p.data[0] = types[t];
      EXPECT_EQ(static_cast<bool>(crtp::decode_generic_setpoint(p)), n == lengths[t])
          << "type " << int{types[t]} << " length " << n;
    }
  }
  crtp::Packet unknown;
  unknown.header = 0x7C;
  unknown.size = 1;
  unknown.data[0] = 3;  // CPPM: not encoded by fbpf
  EXPECT_EQ(crtp::decode_generic_setpoint(unknown).error(), crtp::DecodeError::kWrongType);
  EXPECT_EQ(crtp::decode_generic_setpoint(crtp::null_packet()).error(),
            crtp::DecodeError::kWrongPort);
}

TEST(CrtpQuaternion, ByteExactCompression) {
  EXPECT_EQ(crtp::compress_quaternion({0.0F, 0.0F, 0.0F, 1.0F}), 0xC0000000U);
  // All equal: the first is the largest; the others are round(511 * 0.5 / sqrt(1/2)) = 361.
  EXPECT_EQ(crtp::compress_quaternion({0.5F, 0.5F, 0.5F, 0.5F}), 0x1695A569U);
  // Yaw -90°: z is the largest and negative, so every sign is flipped.
  const float h = std::sqrt(0.5F);
  EXPECT_EQ(crtp::compress_quaternion({0.0F, 0.0F, -h, h}), 0xA00803FFU);
  const auto q = crtp::decompress_quaternion(0xA00803FFU);
  EXPECT_NEAR(q.z, h, 1e-3);
  EXPECT_NEAR(q.w, -h, 1e-3);
  // Zero or NaN input: identity.
  EXPECT_EQ(crtp::compress_quaternion({0.0F, 0.0F, 0.0F, 0.0F}), 0xC0000000U);
  EXPECT_EQ(crtp::compress_quaternion({NAN, 0.0F, 0.0F, 1.0F}), 0xC0000000U);
}

TEST(CrtpQuaternion, RoundTripWithinOneStep) {
  // Property: for many unit quaternions the decompressed one is ±q within the 9-bit step.
  std::uint32_t seed = 12345;
  auto next = [&seed] {
    seed = seed * 1664525U + 1013904223U;
    return static_cast<float>(seed >> 8) / static_cast<float>(1U << 24) * 2.0F - 1.0F;
  };
  for (int i = 0; i < 2000; ++i) {
    crtp::Quaternion q{next(), next(), next(), next()};
    const float n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    q = {q.x / n, q.y / n, q.z / n, q.w / n};
    const auto r = crtp::decompress_quaternion(crtp::compress_quaternion(q));
    const float dot = std::fabs(q.x * r.x + q.y * r.y + q.z * r.z + q.w * r.w);
    EXPECT_GT(dot, 0.99999F - 2e-5F) << i;
  }
}

TEST(CrtpLocalization, ExternalPositionAndPose) {
  EXPECT_EQ(frame(crtp::encode_external_position({1.0F, 2.0F, 0.5F})),
            (Bytes{0x6C, F_1, F_2, F_HALF}));
  const crtp::ExternalPose pose{{1.0F, 2.0F, 0.5F}, {0.0F, 0.0F, 0.0F, 1.0F}};
  const auto p = crtp::encode_external_pose(pose);
  EXPECT_EQ(frame(p), (Bytes{0x6D, 0x08, F_1, F_2, F_HALF, F_0, F_0, F_0, F_1}));
  EXPECT_EQ(p.size, 29);
  auto back = crtp::decode_external_pose(p);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->position.y_m, 2.0F);
  EXPECT_EQ(back->attitude.w, 1.0F);
  auto pos = crtp::decode_external_position(crtp::encode_external_position({1.0F, 2.0F, 0.5F}));
  ASSERT_TRUE(pos);
  EXPECT_EQ(pos->z_m, 0.5F);
}

TEST(CrtpLocalization, PackedForms) {
  const crtp::PackedPose poses[] = {
      {7, {{1.0F, -0.5F, 0.25F}, {0.0F, 0.0F, 0.0F, 1.0F}}},
      {8, {{-1.0F, 0.0F, 100.0F}, {0.5F, 0.5F, 0.5F, 0.5F}}},  // z saturates at 32.767 m
  };
  const auto p = crtp::encode_external_pose_packed(poses);
  EXPECT_EQ(frame(p),
            (Bytes{0x6D, 0x09, 0x07, 0xE8, 0x03, 0x0C, 0xFE, 0xFA, 0x00, 0x00, 0x00, 0x00,
                   0xC0, 0x08, 0x18, 0xFC, 0x00, 0x00, 0xFF, 0x7F, 0x69, 0xA5, 0x95, 0x16}));
  std::array<crtp::PackedPose, crtp::kMaxPackedPoses> out{};
  auto n = crtp::decode_external_pose_packed(p, out);
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, 2U);
  EXPECT_EQ(out[1].id, 8);
  EXPECT_FLOAT_EQ(out[1].pose.position.z_m, 32.767F);
  EXPECT_NEAR(out[1].pose.attitude.y, 0.5F, 2e-3);

  const crtp::PackedPosition positions[] = {{7, {1.0F, -0.5F, 0.25F}}};
  EXPECT_EQ(frame(crtp::encode_external_position_packed(positions)),
            (Bytes{0x6E, 0x07, 0xE8, 0x03, 0x0C, 0xFE, 0xFA, 0x00}));
  std::array<crtp::PackedPosition, crtp::kMaxPackedPositions> pos_out{};
  auto m = crtp::decode_external_position_packed(crtp::encode_external_position_packed(positions),
                                                 pos_out);
  ASSERT_TRUE(m);
  EXPECT_EQ(*m, 1U);
  EXPECT_FLOAT_EQ(pos_out[0].position.y_m, -0.5F);

  crtp::Packet bad = p;
  bad.size = 5;  // not a whole entry
  EXPECT_EQ(crtp::decode_external_pose_packed(bad, out).error(), crtp::DecodeError::kTooShort);
}

TEST(CrtpService, SupervisorAndOlderPlatformForms) {
  EXPECT_EQ(frame(crtp::encode_arm(true, 12)), (Bytes{0x9D, 0x01, 0x01}));
  EXPECT_EQ(frame(crtp::encode_arm(false, 12)), (Bytes{0x9D, 0x01, 0x00}));
  EXPECT_EQ(frame(crtp::encode_arm(true, 10)), (Bytes{0xDC, 0x01, 0x01}));
  EXPECT_EQ(frame(crtp::encode_crash_recovery(12)), (Bytes{0x9D, 0x02}));
  EXPECT_EQ(frame(crtp::encode_crash_recovery(9)), (Bytes{0xDC, 0x02}));
  EXPECT_EQ(frame(crtp::encode_emergency_stop(12)), (Bytes{0x9D, 0x03}));
  EXPECT_EQ(frame(crtp::encode_emergency_stop(8)), (Bytes{0x6D, 0x03}));
  EXPECT_EQ(frame(crtp::encode_emergency_stop_keepalive(12)), (Bytes{0x9D, 0x04}));
  EXPECT_EQ(frame(crtp::encode_emergency_stop_keepalive(11)), (Bytes{0x6D, 0x04}));
}

TEST(CrtpService, VersionEchoSafelink) {
  EXPECT_EQ(frame(crtp::encode_version_request(crtp::VersionCommand::kProtocol)),
            (Bytes{0xDD, 0x00}));
  EXPECT_EQ(frame(crtp::encode_version_request(crtp::VersionCommand::kFirmware)),
            (Bytes{0xDD, 0x01}));
  const std::uint8_t payload[] = {1, 2, 3};
  EXPECT_EQ(frame(crtp::encode_echo(payload)), (Bytes{0xFC, 1, 2, 3}));
  EXPECT_EQ(frame(crtp::encode_link_source()), (Bytes{0xFD}));
  EXPECT_EQ(frame(crtp::encode_safelink_enable()), (Bytes{0xFF, 0x05, 0x01}));
  EXPECT_TRUE(crtp::is_safelink_enable(crtp::encode_safelink_enable()));
  EXPECT_FALSE(crtp::is_safelink_enable(crtp::null_packet()));
  const std::vector<std::uint8_t> long_payload(40, 9);
  EXPECT_EQ(crtp::encode_echo(long_payload).size, crtp::kMaxDataBytes);
}

TEST(CrtpGenericSetpoint, EveryTypeRoundTripsForOldAndNewProtocols) {
  // Property over several value sets: each encoder's output decodes to its type and values
  // (yaw rates counter-clockwise whatever the protocol's wire sign).
  const float sets[][4] = {
      {0.0F, 0.0F, 0.0F, 0.0F}, {1.5F, -2.25F, 30.0F, 0.75F}, {-0.125F, 4.0F, -90.0F, 2.5F}};
  for (const auto& v : sets) {
    for (int version : {8, 9, 10, 12}) {
      const bool fresh = version >= crtp::kProtocolNewYawTypes;
      const auto check = [&](const crtp::Packet& p, crtp::SetpointType type) {
        auto back = crtp::decode_generic_setpoint(p);
        ASSERT_TRUE(back) << "type " << int{p.data[0]} << " version " << version;
        EXPECT_EQ(back->type, type);
        for (std::size_t i = 0; i < 4; ++i) {
          EXPECT_EQ(back->values[i], v[i]) << "type " << int{p.data[0]} << " value " << i;
        }
      };
      check(crtp::encode_velocity_world({v[0], v[1], v[2], v[3]}, version),
            fresh ? crtp::SetpointType::kVelocityWorld : crtp::SetpointType::kVelocityWorldLegacy);
      check(crtp::encode_zdistance({v[0], v[1], v[2], v[3]}, version),
            fresh ? crtp::SetpointType::kZDistance : crtp::SetpointType::kZDistanceLegacy);
      check(crtp::encode_hover({v[0], v[1], v[2], v[3]}, version),
            fresh ? crtp::SetpointType::kHover : crtp::SetpointType::kHoverLegacy);
    }
    auto position = crtp::decode_generic_setpoint(crtp::encode_position({v[0], v[1], v[2], v[3]}));
    ASSERT_TRUE(position);
    EXPECT_EQ(position->type, crtp::SetpointType::kPosition);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(position->values[i], v[i]);
    }
    auto manual = crtp::decode_generic_setpoint(crtp::encode_manual(
        {.roll_deg = v[0], .pitch_deg = v[1], .yaw_rate_ccw_dps = v[2], .thrust = 1234}));
    ASSERT_TRUE(manual);
    EXPECT_EQ(manual->type, crtp::SetpointType::kManual);
    EXPECT_EQ(manual->values[2], v[2]);
    EXPECT_EQ(manual->thrust, 1234);
    EXPECT_FALSE(manual->rate_mode);
    auto legacy = crtp::decode_legacy_setpoint(crtp::encode_legacy_setpoint(
        {.roll_right_down_deg = v[0], .pitch_nose_down_deg = v[1], .yaw_rate_cw_dps = v[2]}));
    ASSERT_TRUE(legacy);
    EXPECT_EQ(legacy->roll_right_down_deg, v[0]);
    EXPECT_EQ(legacy->pitch_nose_down_deg, v[1]);
    EXPECT_EQ(legacy->yaw_rate_cw_dps, v[2]);
  }
  auto stop = crtp::decode_generic_setpoint(crtp::encode_stop_setpoint());
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->type, crtp::SetpointType::kStop);
}
