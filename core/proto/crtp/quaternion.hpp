// The Crazyflie's compressed unit quaternion (firmware quatcompress.h; docs/crtp.md §3.2),
// used by the full-state setpoint and the packed external pose. 32 bits: bits 31-30 hold the
// index of the largest |component| in [x, y, z, w] order; the other three follow in index order,
// 10 bits each (bits 29-20, 19-10, 9-0): a sign bit (relative to the largest, which is made
// positive since -q is the same rotation) and a 9-bit magnitude round(511·|q_i|/√½).
// Thread context: any.
#pragma once

#include <array>
#include <cstdint>

namespace fbpf::core::proto::crtp {

// Components in the firmware's order.
struct Quaternion {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  float w = 1.0F;
};

// `q` need not be normalised; a zero or non-finite quaternion compresses as the identity.
[[nodiscard]] std::uint32_t compress_quaternion(const Quaternion& q);

// The unit quaternion with its largest component positive (at most ~0.0014 per component from
// the compressed one, the 9-bit step of √½).
[[nodiscard]] Quaternion decompress_quaternion(std::uint32_t compressed);

}  // namespace fbpf::core::proto::crtp
