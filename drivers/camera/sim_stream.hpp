// The sim:// frame stream: how the simulator process hands rendered frames, with its own
// timestamps, to a camera in another process. A UNIX stream socket; the simulator listens
// (SimFrameSender), cameras connect (SimCamera). Every message is a fixed 48-byte header,
// then `payload_bytes` of luma (rows of `stride_bytes`). Host byte order: both ends are on one
// host. On connect the sender first sends a kFormat message (no payload) announcing the size
// every following kFrame message has.
//
//   offset size field
//        0    4 magic 'F','B','C','S'
//        4    2 version (1)
//        6    2 kind: 1 format, 2 frame
//        8    4 width_px        1..4096
//       12    4 height_px       1..4096
//       16    4 stride_bytes    width_px..16384
//       20    1 field           0 progressive, 1 interlaced, 2 top, 3 bottom
//       21    3 reserved (0)
//       24    8 t_ns            int64 CLOCK_MONOTONIC ns (or the simulator's clock), frames only
//       32    8 sequence        uint64, +1 per frame; gaps are drops
//       40    4 payload_bytes   0 for kFormat, stride_bytes * height_px for kFrame
//       44    4 reserved (0)
// Thread context: pure functions, any thread.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/camera/camera.hpp"

namespace fbpf::drivers::camera::sim_stream {

inline constexpr std::size_t kHeaderBytes = 48;
inline constexpr std::uint16_t kVersion = 1;
inline constexpr int kMaxSidePx = 4096;
inline constexpr int kMaxStrideBytes = 16384;

enum class Kind : std::uint16_t { kFormat = 1, kFrame = 2 };

struct Header {
  Kind kind = Kind::kFrame;
  int width_px = 0;
  int height_px = 0;
  int stride_bytes = 0;
  Field field = Field::kProgressive;
  std::int64_t t_ns = 0;
  std::uint64_t sequence = 0;
  std::uint32_t payload_bytes = 0;
};

void encode(const Header& header, std::uint8_t (&out)[kHeaderBytes]) noexcept;

enum class DecodeError : std::uint8_t {
  kOk,
  kShort,
  kMagic,
  kBadVersion,
  kKind,
  kSize,
  kStride,
  kField,
  kPayload,
  kReserved,
};
[[nodiscard]] const char* to_string(DecodeError error);

// Validates everything: a header that decodes is safe to act on (sizes bounded, payload exact).
[[nodiscard]] DecodeError decode(const std::uint8_t* data, std::size_t size, Header& out) noexcept;

}  // namespace fbpf::drivers::camera::sim_stream
