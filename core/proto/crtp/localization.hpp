// External position and pose for the Crazyflie's estimator (port 6, docs/crtp.md §3.4), as
// a motion-capture system feeds it. Positions in metres in the Crazyflie's world frame.
// Thread context: any; no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "core/proto/crtp/packet.hpp"
#include "core/proto/crtp/quaternion.hpp"

namespace fbpf::core::proto::crtp {

// 6:0, 12 data bytes: x, y, z as f32.
struct ExternalPosition {
  float x_m = 0.0F;
  float y_m = 0.0F;
  float z_m = 0.0F;
};
[[nodiscard]] Packet encode_external_position(const ExternalPosition& p);
[[nodiscard]] Decoded<ExternalPosition> decode_external_position(const Packet& p);

// 6:1 type 8 (EXT_POSE), 29 data bytes: x, y, z, qx, qy, qz, qw as f32.
struct ExternalPose {
  ExternalPosition position;
  Quaternion attitude;
};
[[nodiscard]] Packet encode_external_pose(const ExternalPose& p);
[[nodiscard]] Decoded<ExternalPose> decode_external_pose(const Packet& p);

// One entry of the packed forms. `id` is the low byte of the Crazyflie's radio address: a
// Crazyflie takes its own entry as its pose and the others as peers.
struct PackedPose {
  std::uint8_t id = 0;
  ExternalPose pose;  // millimetre resolution, saturated to ±32.767 m; compressed quaternion
};
struct PackedPosition {
  std::uint8_t id = 0;
  ExternalPosition position;  // millimetre resolution, saturated
};

// 6:1 type 9 (EXT_POSE_PACKED): up to 2 × {u8 id, i16 x, y, z mm, u32 quaternion} (11 bytes).
inline constexpr std::size_t kMaxPackedPoses = 2;
// 6:2: up to 4 × {u8 id, i16 x, y, z mm} (7 bytes).
inline constexpr std::size_t kMaxPackedPositions = 4;

// Entries beyond the maximum are not encoded: the caller splits (asserted in debug builds).
[[nodiscard]] Packet encode_external_pose_packed(std::span<const PackedPose> poses);
[[nodiscard]] Packet encode_external_position_packed(std::span<const PackedPosition> positions);

// Decoders return the number of entries written to `out` (which must hold the maximum).
[[nodiscard]] Decoded<std::size_t> decode_external_pose_packed(
    const Packet& p, std::span<PackedPose, kMaxPackedPoses> out);
[[nodiscard]] Decoded<std::size_t> decode_external_position_packed(
    const Packet& p, std::span<PackedPosition, kMaxPackedPositions> out);

}  // namespace fbpf::core::proto::crtp
