#include "core/proto/crtp/localization.hpp"

#include <cassert>

namespace fbpf::core::proto::crtp {

namespace {

constexpr std::uint8_t kPositionChannel = 0;
constexpr std::uint8_t kGenericChannel = 1;
constexpr std::uint8_t kPositionPackedChannel = 2;
constexpr std::uint8_t kTypeExtPose = 8;
constexpr std::uint8_t kTypeExtPosePacked = 9;
constexpr std::size_t kPositionBytes = 12;
constexpr std::size_t kPoseBytes = 1 + 28;
constexpr std::size_t kPackedPoseBytes = 11;
constexpr std::size_t kPackedPositionBytes = 7;
constexpr double kMmPerM = 1000.0;

void write_position_mm(PayloadWriter& w, const ExternalPosition& p) {
  w.i16(saturate_i16(static_cast<double>(p.x_m) * kMmPerM));
  w.i16(saturate_i16(static_cast<double>(p.y_m) * kMmPerM));
  w.i16(saturate_i16(static_cast<double>(p.z_m) * kMmPerM));
}

ExternalPosition read_position_mm(PayloadReader& r) {
  ExternalPosition p;
  p.x_m = static_cast<float>(r.i16() / kMmPerM);
  p.y_m = static_cast<float>(r.i16() / kMmPerM);
  p.z_m = static_cast<float>(r.i16() / kMmPerM);
  return p;
}

Decoded<void> check_size(const Packet& p, std::size_t expected) {
  if (p.size != expected) {
    return decode_error(p.size < expected ? DecodeError::kTooShort : DecodeError::kOversize);
  }
  return {};
}

}  // namespace

Packet encode_external_position(const ExternalPosition& position) {
  Packet p;
  p.header = make_header(Port::kLocalization, kPositionChannel);
  PayloadWriter w(p);
  w.f32(position.x_m);
  w.f32(position.y_m);
  w.f32(position.z_m);
  return p;
}

Decoded<ExternalPosition> decode_external_position(const Packet& p) {
  if (!p.is(Port::kLocalization, kPositionChannel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  if (auto ok = check_size(p, kPositionBytes); !ok) {
    return decode_error(ok.error());
  }
  PayloadReader r(p.payload());
  ExternalPosition out;
  out.x_m = r.f32();
  out.y_m = r.f32();
  out.z_m = r.f32();
  return out;
}

Packet encode_external_pose(const ExternalPose& pose) {
  Packet p;
  p.header = make_header(Port::kLocalization, kGenericChannel);
  PayloadWriter w(p);
  w.u8(kTypeExtPose);
  w.f32(pose.position.x_m);
  w.f32(pose.position.y_m);
  w.f32(pose.position.z_m);
  w.f32(pose.attitude.x);
  w.f32(pose.attitude.y);
  w.f32(pose.attitude.z);
  w.f32(pose.attitude.w);
  return p;
}

Decoded<ExternalPose> decode_external_pose(const Packet& p) {
  if (auto ok = expect_typed(p, Port::kLocalization, kGenericChannel, kTypeExtPose); !ok) {
    return decode_error(ok.error());
  }
  if (auto ok = check_size(p, kPoseBytes); !ok) {
    return decode_error(ok.error());
  }
  PayloadReader r(p.payload().subspan(1));
  ExternalPose out;
  out.position.x_m = r.f32();
  out.position.y_m = r.f32();
  out.position.z_m = r.f32();
  out.attitude.x = r.f32();
  out.attitude.y = r.f32();
  out.attitude.z = r.f32();
  out.attitude.w = r.f32();
  return out;
}

Packet encode_external_pose_packed(std::span<const PackedPose> poses) {
  assert(poses.size() <= kMaxPackedPoses);
  Packet p;
  p.header = make_header(Port::kLocalization, kGenericChannel);
  PayloadWriter w(p);
  w.u8(kTypeExtPosePacked);
  for (std::size_t i = 0; i < poses.size() && i < kMaxPackedPoses; ++i) {
    w.u8(poses[i].id);
    write_position_mm(w, poses[i].pose.position);
    w.u32(compress_quaternion(poses[i].pose.attitude));
  }
  return p;
}

Packet encode_external_position_packed(std::span<const PackedPosition> positions) {
  assert(positions.size() <= kMaxPackedPositions);
  Packet p;
  p.header = make_header(Port::kLocalization, kPositionPackedChannel);
  PayloadWriter w(p);
  for (std::size_t i = 0; i < positions.size() && i < kMaxPackedPositions; ++i) {
    w.u8(positions[i].id);
    write_position_mm(w, positions[i].position);
  }
  return p;
}

Decoded<std::size_t> decode_external_pose_packed(const Packet& p,
                                                 std::span<PackedPose, kMaxPackedPoses> out) {
  if (auto ok = expect_typed(p, Port::kLocalization, kGenericChannel, kTypeExtPosePacked); !ok) {
    return decode_error(ok.error());
  }
  const std::size_t body = p.size - std::size_t{1};
  if (body % kPackedPoseBytes != 0) {
    return decode_error(DecodeError::kTooShort);
  }
  const std::size_t count = body / kPackedPoseBytes;
  if (count > kMaxPackedPoses) {
    return decode_error(DecodeError::kOversize);
  }
  PayloadReader r(p.payload().subspan(1));
  for (std::size_t i = 0; i < count; ++i) {
    out[i].id = r.u8();
    out[i].pose.position = read_position_mm(r);
    out[i].pose.attitude = decompress_quaternion(r.u32());
  }
  return count;
}

Decoded<std::size_t> decode_external_position_packed(
    const Packet& p, std::span<PackedPosition, kMaxPackedPositions> out) {
  if (!p.is(Port::kLocalization, kPositionPackedChannel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  if (p.size % kPackedPositionBytes != 0) {
    return decode_error(DecodeError::kTooShort);
  }
  const std::size_t count = p.size / kPackedPositionBytes;
  if (count > kMaxPackedPositions) {
    return decode_error(DecodeError::kOversize);
  }
  PayloadReader r(p.payload());
  for (std::size_t i = 0; i < count; ++i) {
    out[i].id = r.u8();
    out[i].position = read_position_mm(r);
  }
  return count;
}

}  // namespace fbpf::core::proto::crtp
