// Luma extraction from the layouts capture cards deliver. Pure functions over caller-owned
// buffers: no allocation. Compiled with -O3 and SSE2 (docs/realtime.md §8: at -O2 GCC leaves the
// YUYV loop scalar, 10x slower).
// Thread context: any (reentrant).
#pragma once

#include <cstdint>

namespace fbpf::drivers::camera {

// YUYV (Y0 U Y1 V) -> 8-bit luma: every even byte. `src_stride_bytes` is the driver's
// bytesperline (>= 2 * width_px); one field is converted by passing twice the frame's stride
// and the field's first row.
void yuyv_to_luma(const std::uint8_t* src, int src_stride_bytes, std::uint8_t* dst,
                  int dst_stride_bytes, int width_px, int height_px) noexcept;

// 8-bit grey rows copied as they are (GREY passthrough, or one field of it with a doubled stride).
void copy_luma(const std::uint8_t* src, int src_stride_bytes, std::uint8_t* dst,
               int dst_stride_bytes, int width_px, int height_px) noexcept;

// The reference: the plain loop, for tests and the benchmark's comparison.
void yuyv_to_luma_scalar(const std::uint8_t* src, int src_stride_bytes, std::uint8_t* dst,
                         int dst_stride_bytes, int width_px, int height_px) noexcept;

}  // namespace fbpf::drivers::camera
