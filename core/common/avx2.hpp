// Run-time dispatch to AVX2 loops. The build targets plain x86-64; a hot loop may have a
// version compiled for AVX2 (FBPF_AVX2 on the function, FBPF_AVX2_INLINE on its helpers),
// chosen where cpu_has_avx2() says so. Such loops must give the same results as their portable
// versions, bit for bit, and have a test that says so.
// Inside an AVX2 function, use only intrinsics and FBPF_AVX2_INLINE helpers: lambdas and
// OpenCV's universal intrinsics are compiled for the plain target and cannot be inlined there.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FBPF_HAVE_AVX2 1
#include <cstdint>

#include <immintrin.h>

#define FBPF_AVX2 __attribute__((target("avx2")))
#define FBPF_AVX2_INLINE __attribute__((target("avx2"), always_inline)) inline
#else
#define FBPF_HAVE_AVX2 0
#endif

namespace fbpf::simd {

[[nodiscard]] inline bool cpu_has_avx2() {
#if FBPF_HAVE_AVX2
  return static_cast<bool>(__builtin_cpu_supports("avx2"));  // int in GCC, bool in Clang
#else
  return false;
#endif
}

#if FBPF_HAVE_AVX2
// 16 (8) bytes widened to 16-bit lanes.
FBPF_AVX2_INLINE __m256i widen16(const std::uint8_t* p) {
  return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}

FBPF_AVX2_INLINE __m128i widen8(const std::uint8_t* p) {
  return _mm_cvtepu8_epi16(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)));
}
#endif

}  // namespace fbpf::simd
