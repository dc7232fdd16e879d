#include "drivers/camera/luma_convert.hpp"

#include <cstddef>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace fbpf::drivers::camera {

namespace {

inline const std::uint8_t* row(const std::uint8_t* base, int stride, int y) {
  return base + static_cast<std::ptrdiff_t>(stride) * y;
}
inline std::uint8_t* row(std::uint8_t* base, int stride, int y) {
  return base + static_cast<std::ptrdiff_t>(stride) * y;
}

void yuyv_row_scalar(const std::uint8_t* s, std::uint8_t* d, int x0, int width_px) {
  for (int x = x0; x < width_px; ++x) {
    d[x] = s[2 * x];
  }
}

}  // namespace

void yuyv_to_luma_scalar(const std::uint8_t* src, int src_stride_bytes, std::uint8_t* dst,
                         int dst_stride_bytes, int width_px, int height_px) noexcept {
  for (int y = 0; y < height_px; ++y) {
    yuyv_row_scalar(row(src, src_stride_bytes, y), row(dst, dst_stride_bytes, y), 0, width_px);
  }
}

void yuyv_to_luma(const std::uint8_t* src, int src_stride_bytes, std::uint8_t* dst,
                  int dst_stride_bytes, int width_px, int height_px) noexcept {
#if defined(__SSE2__)
  const __m128i even_bytes = _mm_set1_epi16(0x00FF);
  constexpr int kPixelsPerStep = 16;
  for (int y = 0; y < height_px; ++y) {
    const std::uint8_t* s = row(src, src_stride_bytes, y);
    std::uint8_t* d = row(dst, dst_stride_bytes, y);
    int x = 0;
    for (; x + kPixelsPerStep <= width_px; x += kPixelsPerStep) {
      // 32 bytes of YUYV hold 16 luma bytes at the even positions: mask the odd ones off and
      // pack the 16-bit lanes down to bytes (the values fit, so no saturation happens).
      const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 2 * x));
      const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 2 * x + 16));
      const __m128i luma =
          _mm_packus_epi16(_mm_and_si128(a, even_bytes), _mm_and_si128(b, even_bytes));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(d + x), luma);
    }
    yuyv_row_scalar(s, d, x, width_px);
  }
#else
  yuyv_to_luma_scalar(src, src_stride_bytes, dst, dst_stride_bytes, width_px, height_px);
#endif
}

void copy_luma(const std::uint8_t* src, int src_stride_bytes, std::uint8_t* dst,
               int dst_stride_bytes, int width_px, int height_px) noexcept {
  if (src_stride_bytes == width_px && dst_stride_bytes == width_px) {
    std::memcpy(dst, src, static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px));
    return;
  }
  for (int y = 0; y < height_px; ++y) {
    std::memcpy(row(dst, dst_stride_bytes, y), row(src, src_stride_bytes, y),
                static_cast<std::size_t>(width_px));
  }
}

}  // namespace fbpf::drivers::camera
