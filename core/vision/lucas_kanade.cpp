#include "core/vision/lucas_kanade.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/core/hal/intrin.hpp>

#include "core/common/avx2.hpp"

namespace fbpf::core::vision {

namespace {

constexpr int kLanes = 8;       // int16 lanes of a 128-bit register
constexpr int kWeightBits = 8;  // bilinear weights in 1/256: 255·256 fits 16 bits
constexpr int kWeightOne = 1 << kWeightBits;
constexpr int kIntensityShift = 3;                  // sums of weights·pixel >> 3 = pixel × 32
constexpr double kGradientScale = 1.0 / (1 << 20);  // OpenCV's FLT_SCALE on Scharr² sums
constexpr float kOscillationPx = 0.01f;

int round_up(int value, int multiple) {
  return (value + multiple - 1) / multiple * multiple;
}

struct Weights {
  int x = 0;  // integer origin
  int y = 0;
  cv::v_uint16x8 w00, w01, w10, w11;
  std::array<std::uint16_t, 4> k{};  // the same four weights as integers
};

Weights weights_at(float ox, float oy) {
  Weights w;
  const float fx = std::floor(ox);
  const float fy = std::floor(oy);
  w.x = static_cast<int>(fx);
  w.y = static_cast<int>(fy);
  w.k = bilinear_weights_q8(ox - fx, oy - fy);
  w.w00 = cv::v_setall_u16(w.k[0]);
  w.w01 = cv::v_setall_u16(w.k[1]);
  w.w10 = cv::v_setall_u16(w.k[2]);
  w.w11 = cv::v_setall_u16(w.k[3]);
  return w;
}

// `width` (a multiple of 8) samples of one row: out[c] = bilinear(c) × 32.
inline void sample_row(const std::uint8_t* s0, const std::uint8_t* s1, int width, const Weights& w,
                       std::int16_t* out) {
  const cv::v_uint16x8 round = cv::v_setall_u16(1 << (kIntensityShift - 1));
  for (int c = 0; c < width; c += kLanes) {
    const cv::v_uint16x8 a = cv::v_load_expand(s0 + c);
    const cv::v_uint16x8 b = cv::v_load_expand(s0 + c + 1);
    const cv::v_uint16x8 d = cv::v_load_expand(s1 + c);
    const cv::v_uint16x8 e = cv::v_load_expand(s1 + c + 1);
    cv::v_uint16x8 v = cv::v_mul_wrap(a, w.w00) + cv::v_mul_wrap(b, w.w01) +
                       cv::v_mul_wrap(d, w.w10) + cv::v_mul_wrap(e, w.w11);
    v = (v + round) >> kIntensityShift;
    cv::v_store(out + c, cv::v_reinterpret_as_s16(v));
  }
}

// (3·a + 10·b) / 32 per lane, in 32 bits: Scharr's smoothing of two differences.
inline cv::v_int16x8 scharr(const cv::v_int16x8& a, const cv::v_int16x8& b) {
  const cv::v_int16x8 k(3, 10, 3, 10, 3, 10, 3, 10);
  cv::v_int16x8 lo, hi;
  cv::v_zip(a, b, lo, hi);
  return cv::v_pack(cv::v_dotprod(lo, k) >> 5, cv::v_dotprod(hi, k) >> 5);
}

#if FBPF_HAVE_AVX2
// The same loops with 16 lanes where the SSE ones have 8, lane for lane the same integers; the
// per-row integer sums are folded back to the SSE loops' 4 lanes before they meet floats, so
// every float is added in the same order and the results are the same bit for bit.
struct Weights16 {
  __m256i w00, w01, w10, w11;
};

FBPF_AVX2_INLINE Weights16 weights16(const std::array<std::uint16_t, 4>& k) {
  return {_mm256_set1_epi16(static_cast<short>(k[0])), _mm256_set1_epi16(static_cast<short>(k[1])),
          _mm256_set1_epi16(static_cast<short>(k[2])), _mm256_set1_epi16(static_cast<short>(k[3]))};
}

using simd::widen16;
using simd::widen8;

// sample_row()'s 16 samples at s0 + c.
// Saturating sums, as cv::v_uint16x8's operator+ (with weights summing to 256 they never
// saturate).
FBPF_AVX2_INLINE __m256i sample16(const std::uint8_t* s0, const std::uint8_t* s1, int c,
                                  const Weights16& w) {
  __m256i v = _mm256_mullo_epi16(widen16(s0 + c), w.w00);
  v = _mm256_adds_epu16(v, _mm256_mullo_epi16(widen16(s0 + c + 1), w.w01));
  v = _mm256_adds_epu16(v, _mm256_mullo_epi16(widen16(s1 + c), w.w10));
  v = _mm256_adds_epu16(v, _mm256_mullo_epi16(widen16(s1 + c + 1), w.w11));
  return _mm256_srli_epi16(_mm256_adds_epu16(v, _mm256_set1_epi16(1 << (kIntensityShift - 1))),
                           kIntensityShift);
}

// The same for 8 samples (the tail of a window 8 wider than a multiple of 16).
FBPF_AVX2_INLINE __m128i sample8(const std::uint8_t* s0, const std::uint8_t* s1, int c,
                                 const Weights16& w) {
  __m128i v = _mm_mullo_epi16(widen8(s0 + c), _mm256_castsi256_si128(w.w00));
  v = _mm_adds_epu16(v, _mm_mullo_epi16(widen8(s0 + c + 1), _mm256_castsi256_si128(w.w01)));
  v = _mm_adds_epu16(v, _mm_mullo_epi16(widen8(s1 + c), _mm256_castsi256_si128(w.w10)));
  v = _mm_adds_epu16(v, _mm_mullo_epi16(widen8(s1 + c + 1), _mm256_castsi256_si128(w.w11)));
  return _mm_srli_epi16(_mm_adds_epu16(v, _mm_set1_epi16(1 << (kIntensityShift - 1))),
                        kIntensityShift);
}

FBPF_AVX2_INLINE __m256i scharr16(__m256i a, __m256i b) {
  const __m256i k = _mm256_set1_epi32((10 << 16) | 3);
  // Unpack and pack both work within 128-bit halves: the lanes come back in order.
  return _mm256_packs_epi32(
      _mm256_srai_epi32(_mm256_madd_epi16(_mm256_unpacklo_epi16(a, b), k), 5),
      _mm256_srai_epi32(_mm256_madd_epi16(_mm256_unpackhi_epi16(a, b), k), 5));
}

FBPF_AVX2_INLINE __m128i scharr8(__m128i a, __m128i b) {
  const __m128i k = _mm_set1_epi32((10 << 16) | 3);
  return _mm_packs_epi32(_mm_srai_epi32(_mm_madd_epi16(_mm_unpacklo_epi16(a, b), k), 5),
                         _mm_srai_epi32(_mm_madd_epi16(_mm_unpackhi_epi16(a, b), k), 5));
}

FBPF_AVX2_INLINE __m256i at16(const std::int16_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

FBPF_AVX2_INLINE __m128i at8(const std::int16_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

FBPF_AVX2_INLINE __m128i fold(__m256i v) {
  return _mm_add_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
}

// cv::v_reduce_sum of a v_float32x4, the same additions.
FBPF_AVX2_INLINE float reduce_sum(__m128 v) {
  v = _mm_add_ps(v, _mm_castsi128_ps(_mm_srli_si128(_mm_castps_si128(v), 8)));
  v = _mm_add_ps(v, _mm_castsi128_ps(_mm_srli_si128(_mm_castps_si128(v), 4)));
  return _mm_cvtss_f32(v);
}

// make_template() from its bounds check on: the patch sampled, the template's intensities and
// gradients, and the gradient matrix g = (Σgx², Σgx·gy, Σgy²).
FBPF_AVX2 void make_template_avx2(const std::uint8_t* src, std::ptrdiff_t step, int h, int pw,
                                  int padded, int ww, const std::array<std::uint16_t, 4>& k,
                                  std::int16_t* patch, std::int16_t* ti, std::int16_t* tx,
                                  std::int16_t* ty, float g[3]) {
  const Weights16 w = weights16(k);
  for (int r = 0; r < h + 2; ++r) {
    const std::uint8_t* s0 = src + r * step;
    const std::uint8_t* s1 = s0 + step;
    std::int16_t* out = patch + r * pw;
    int c = 0;
    for (; c + 16 <= pw; c += 16)
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + c), sample16(s0, s1, c, w));
    for (; c < pw; c += 8)
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + c), sample8(s0, s1, c, w));
  }
  __m128 a11 = _mm_setzero_ps();
  __m128 a12 = _mm_setzero_ps();
  __m128 a22 = _mm_setzero_ps();
  for (int r = 0; r < h; ++r) {
    const std::int16_t* p0 = patch + r * pw;
    const std::int16_t* p1 = p0 + pw;
    const std::int16_t* p2 = p1 + pw;
    std::int16_t* rti = ti + r * padded;
    std::int16_t* rtx = tx + r * padded;
    std::int16_t* rty = ty + r * padded;
    int c = 0;
    for (; c + 16 <= padded; c += 16) {
      const __m256i u0 = at16(p0 + c), u1 = at16(p0 + c + 1), u2 = at16(p0 + c + 2);
      const __m256i m0 = at16(p1 + c), m1 = at16(p1 + c + 1), m2 = at16(p1 + c + 2);
      const __m256i d0 = at16(p2 + c), d1 = at16(p2 + c + 1), d2 = at16(p2 + c + 2);
      const __m256i gx =
          scharr16(_mm256_add_epi16(_mm256_sub_epi16(u2, u0), _mm256_sub_epi16(d2, d0)),
                   _mm256_sub_epi16(m2, m0));
      const __m256i gy =
          scharr16(_mm256_add_epi16(_mm256_sub_epi16(d0, u0), _mm256_sub_epi16(d2, u2)),
                   _mm256_sub_epi16(d1, u1));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(rti + c), m1);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(rtx + c), gx);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(rty + c), gy);
    }
    for (; c < padded; c += 8) {
      const __m128i u0 = at8(p0 + c), u1 = at8(p0 + c + 1), u2 = at8(p0 + c + 2);
      const __m128i m0 = at8(p1 + c), m1 = at8(p1 + c + 1), m2 = at8(p1 + c + 2);
      const __m128i d0 = at8(p2 + c), d1 = at8(p2 + c + 1), d2 = at8(p2 + c + 2);
      const __m128i gx = scharr8(_mm_add_epi16(_mm_sub_epi16(u2, u0), _mm_sub_epi16(d2, d0)),
                                 _mm_sub_epi16(m2, m0));
      const __m128i gy = scharr8(_mm_add_epi16(_mm_sub_epi16(d0, u0), _mm_sub_epi16(d2, u2)),
                                 _mm_sub_epi16(d1, u1));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(rti + c), m1);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(rtx + c), gx);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(rty + c), gy);
    }
    for (c = ww; c < padded; ++c) {
      rtx[c] = 0;
      rty[c] = 0;
    }
    __m256i s11 = _mm256_setzero_si256();
    __m256i s12 = _mm256_setzero_si256();
    __m256i s22 = _mm256_setzero_si256();
    for (c = 0; c + 16 <= padded; c += 16) {
      const __m256i gx = at16(rtx + c);
      const __m256i gy = at16(rty + c);
      s11 = _mm256_add_epi32(s11, _mm256_madd_epi16(gx, gx));
      s12 = _mm256_add_epi32(s12, _mm256_madd_epi16(gx, gy));
      s22 = _mm256_add_epi32(s22, _mm256_madd_epi16(gy, gy));
    }
    __m128i t11 = fold(s11);
    __m128i t12 = fold(s12);
    __m128i t22 = fold(s22);
    for (; c < padded; c += 8) {
      const __m128i gx = at8(rtx + c);
      const __m128i gy = at8(rty + c);
      t11 = _mm_add_epi32(t11, _mm_madd_epi16(gx, gx));
      t12 = _mm_add_epi32(t12, _mm_madd_epi16(gx, gy));
      t22 = _mm_add_epi32(t22, _mm_madd_epi16(gy, gy));
    }
    a11 = _mm_add_ps(a11, _mm_cvtepi32_ps(t11));
    a12 = _mm_add_ps(a12, _mm_cvtepi32_ps(t12));
    a22 = _mm_add_ps(a22, _mm_cvtepi32_ps(t22));
  }
  g[0] = reduce_sum(a11);
  g[1] = reduce_sum(a12);
  g[2] = reduce_sum(a22);
}

// One iteration's mismatch vector b = (Σ(I − T)·gx, Σ(I − T)·gy) over the moving window.
FBPF_AVX2 void mismatch_avx2(const std::uint8_t* src, std::ptrdiff_t step, int h, int padded,
                             const std::array<std::uint16_t, 4>& k, const std::int16_t* ti,
                             const std::int16_t* tx, const std::int16_t* ty, float& b1_out,
                             float& b2_out) {
  const Weights16 w = weights16(k);
  __m128 b1 = _mm_setzero_ps();
  __m128 b2 = _mm_setzero_ps();
  for (int r = 0; r < h; ++r) {
    const std::uint8_t* s0 = src + r * step;
    const std::uint8_t* s1 = s0 + step;
    const std::int16_t* rti = ti + r * padded;
    const std::int16_t* rtx = tx + r * padded;
    const std::int16_t* rty = ty + r * padded;
    __m256i acc1 = _mm256_setzero_si256();
    __m256i acc2 = _mm256_setzero_si256();
    int c = 0;
    for (; c + 16 <= padded; c += 16) {
      const __m256i diff = _mm256_sub_epi16(sample16(s0, s1, c, w), at16(rti + c));
      acc1 = _mm256_add_epi32(acc1, _mm256_madd_epi16(diff, at16(rtx + c)));
      acc2 = _mm256_add_epi32(acc2, _mm256_madd_epi16(diff, at16(rty + c)));
    }
    __m128i t1 = fold(acc1);
    __m128i t2 = fold(acc2);
    for (; c < padded; c += 8) {
      const __m128i diff = _mm_sub_epi16(sample8(s0, s1, c, w), at8(rti + c));
      t1 = _mm_add_epi32(t1, _mm_madd_epi16(diff, at8(rtx + c)));
      t2 = _mm_add_epi32(t2, _mm_madd_epi16(diff, at8(rty + c)));
    }
    b1 = _mm_add_ps(b1, _mm_cvtepi32_ps(t1));
    b2 = _mm_add_ps(b2, _mm_cvtepi32_ps(t2));
  }
  b1_out = reduce_sum(b1);
  b2_out = reduce_sum(b2);
}
#endif

// One iteration's mismatch vector b = (Σ(I − T)·gx, Σ(I − T)·gy) over the moving window at
// `src` (the window's top-left texel); `row` is scratch of one window row.
void mismatch(const std::uint8_t* src, std::ptrdiff_t step, int h, int padded, const Weights& w,
              const std::int16_t* ti, const std::int16_t* tx, const std::int16_t* ty,
              std::int16_t* row, bool use_avx2, float& sb1, float& sb2) {
#if FBPF_HAVE_AVX2
  if (use_avx2) {
    mismatch_avx2(src, step, h, padded, w.k, ti, tx, ty, sb1, sb2);
    return;
  }
#else
  (void)use_avx2;
#endif
  cv::v_float32x4 b1 = cv::v_setzero_f32();
  cv::v_float32x4 b2 = cv::v_setzero_f32();
  for (int r = 0; r < h; ++r) {
    sample_row(src + r * step, src + (r + 1) * step, padded, w, row);
    const std::int16_t* rti = ti + r * padded;
    const std::int16_t* rtx = tx + r * padded;
    const std::int16_t* rty = ty + r * padded;
    cv::v_int32x4 s1 = cv::v_setzero_s32();
    cv::v_int32x4 s2 = cv::v_setzero_s32();
    for (int c = 0; c < padded; c += kLanes) {
      const cv::v_int16x8 diff = cv::v_load(row + c) - cv::v_load(rti + c);
      s1 = s1 + cv::v_dotprod(diff, cv::v_load(rtx + c));
      s2 = s2 + cv::v_dotprod(diff, cv::v_load(rty + c));
    }
    b1 = b1 + cv::v_cvt_f32(s1);
    b2 = b2 + cv::v_cvt_f32(s2);
  }
  sb1 = cv::v_reduce_sum(b1);
  sb2 = cv::v_reduce_sum(b2);
}

}  // namespace

std::array<std::uint16_t, 4> bilinear_weights_q8(float a, float b) {
  // From the rounded offsets A = 256a and B = 256b: w11 = AB/256 rounded, the others by
  // difference. Then w01 = A − w11 ≥ 0 (AB/256 ≤ A), w10 ≥ 0 likewise, and w00 = 256 − A − B + w11
  // ≥ 0 because AB/256 ≥ A + B − 256, an integer, which rounding cannot go below. Rounding the
  // four products separately instead can make them sum to 257, and w00 = −1 then wraps.
  const int wa = static_cast<int>(std::lround(std::clamp(a, 0.0f, 1.0f) * kWeightOne));
  const int wb = static_cast<int>(std::lround(std::clamp(b, 0.0f, 1.0f) * kWeightOne));
  const int w11 = (wa * wb + kWeightOne / 2) >> kWeightBits;
  return {static_cast<std::uint16_t>(kWeightOne - wa - wb + w11),
          static_cast<std::uint16_t>(wa - w11), static_cast<std::uint16_t>(wb - w11),
          static_cast<std::uint16_t>(w11)};
}

int LucasKanade::border_px(const LkParams& params) {
  // Reads reach half a window plus the 8-lane padding and the bilinear neighbour beyond a point
  // that may itself sit half a window outside the image.
  const int half = std::max(params.window_width_px, params.window_height_px) / 2;
  return 2 * half + 2 * kLanes + 2;
}

void LucasKanade::allocate(const LkParams& params) {
  params_ = params;
#if FBPF_HAVE_AVX2
  use_avx2_ = simd::cpu_has_avx2();
#endif
  padded_width_ = round_up(params.window_width_px, kLanes);
  patch_width_ = padded_width_ + kLanes;
  const int h = params.window_height_px;
  patch_.assign(static_cast<std::size_t>((h + 2) * patch_width_), 0);
  const std::size_t area = static_cast<std::size_t>(h * padded_width_);
  ti_.assign(area, 0);
  tx_.assign(area, 0);
  ty_.assign(area, 0);
  row_.assign(static_cast<std::size_t>(padded_width_), 0);
}

bool LucasKanade::make_template(const cv::Mat& image, cv::Point2f p, float g[3]) {
  const int hw = params_.window_width_px / 2;
  const int hh = params_.window_height_px / 2;
  const int h = params_.window_height_px;
  const int border = border_px(params_);
  const Weights w = weights_at(p.x - static_cast<float>(hw + 1), p.y - static_cast<float>(hh + 1));
  if (w.x < -border || w.x + patch_width_ >= image.cols + border || w.y < -border ||
      w.y + h + 2 >= image.rows + border) {
    return false;
  }
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(image.step[0]);
  const std::uint8_t* src = image.ptr<std::uint8_t>(0) + w.y * step + w.x;
#if FBPF_HAVE_AVX2
  if (use_avx2_) {
    make_template_avx2(src, step, h, patch_width_, padded_width_, params_.window_width_px, w.k,
                       patch_.data(), ti_.data(), tx_.data(), ty_.data(), g);
    return true;
  }
#endif
  for (int r = 0; r < h + 2; ++r) {
    sample_row(src + r * step, src + (r + 1) * step, patch_width_, w,
               patch_.data() + r * patch_width_);
  }
  cv::v_float32x4 a11 = cv::v_setzero_f32();
  cv::v_float32x4 a12 = cv::v_setzero_f32();
  cv::v_float32x4 a22 = cv::v_setzero_f32();
  const int pw = patch_width_;
  const int ww = params_.window_width_px;
  for (int r = 0; r < h; ++r) {
    const std::int16_t* p0 = patch_.data() + r * pw;
    const std::int16_t* p1 = p0 + pw;
    const std::int16_t* p2 = p1 + pw;
    std::int16_t* ti = ti_.data() + r * padded_width_;
    std::int16_t* tx = tx_.data() + r * padded_width_;
    std::int16_t* ty = ty_.data() + r * padded_width_;
    for (int c = 0; c < padded_width_; c += kLanes) {
      const cv::v_int16x8 u0 = cv::v_load(p0 + c);
      const cv::v_int16x8 u2 = cv::v_load(p0 + c + 2);
      const cv::v_int16x8 m0 = cv::v_load(p1 + c);
      const cv::v_int16x8 m1 = cv::v_load(p1 + c + 1);
      const cv::v_int16x8 m2 = cv::v_load(p1 + c + 2);
      const cv::v_int16x8 d0 = cv::v_load(p2 + c);
      const cv::v_int16x8 d1 = cv::v_load(p2 + c + 1);
      const cv::v_int16x8 d2 = cv::v_load(p2 + c + 2);
      const cv::v_int16x8 u1 = cv::v_load(p0 + c + 1);
      const cv::v_int16x8 gx = scharr((u2 - u0) + (d2 - d0), m2 - m0);
      const cv::v_int16x8 gy = scharr((d0 - u0) + (d2 - u2), d1 - u1);
      cv::v_store(ti + c, m1);
      cv::v_store(tx + c, gx);
      cv::v_store(ty + c, gy);
    }
    for (int c = ww; c < padded_width_; ++c) {
      tx[c] = 0;
      ty[c] = 0;
    }
    cv::v_int32x4 s11 = cv::v_setzero_s32();
    cv::v_int32x4 s12 = cv::v_setzero_s32();
    cv::v_int32x4 s22 = cv::v_setzero_s32();
    for (int c = 0; c < padded_width_; c += kLanes) {
      const cv::v_int16x8 gx = cv::v_load(tx + c);
      const cv::v_int16x8 gy = cv::v_load(ty + c);
      s11 = s11 + cv::v_dotprod(gx, gx);
      s12 = s12 + cv::v_dotprod(gx, gy);
      s22 = s22 + cv::v_dotprod(gy, gy);
    }
    a11 = a11 + cv::v_cvt_f32(s11);
    a12 = a12 + cv::v_cvt_f32(s12);
    a22 = a22 + cv::v_cvt_f32(s22);
  }
  g[0] = cv::v_reduce_sum(a11);
  g[1] = cv::v_reduce_sum(a12);
  g[2] = cv::v_reduce_sum(a22);
  return true;
}

bool LucasKanade::track_point(const ImagePyramid& a, const ImagePyramid& b, cv::Point2f from,
                              cv::Point2f& to, int max_level) {
  const int hw = params_.window_width_px / 2;
  const int hh = params_.window_height_px / 2;
  const int h = params_.window_height_px;
  const int border = border_px(params_);
  const int top = std::min({max_level, a.levels(), b.levels()});
  const double area = static_cast<double>(params_.window_width_px * params_.window_height_px);
  const float eps_sq = static_cast<float>(params_.epsilon_px * params_.epsilon_px);
  cv::Point2f next = to * (1.0f / static_cast<float>(1 << top));
  for (int level = top; level >= 0; --level) {
    const float scale = 1.0f / static_cast<float>(1 << level);
    const cv::Mat& ia = a.level(level);
    const cv::Mat& ib = b.level(level);
    float g[3];
    if (!make_template(ia, from * scale, g)) {
      return false;
    }
    const auto g11 = static_cast<double>(g[0]);
    const auto g12 = static_cast<double>(g[1]);
    const auto g22 = static_cast<double>(g[2]);
    const double det = g11 * g22 - g12 * g12;
    const double min_eig = (g11 + g22 - std::sqrt((g11 - g22) * (g11 - g22) + 4.0 * g12 * g12)) /
                           (2.0 * area) * kGradientScale;
    if (!(min_eig >= params_.min_eigen) || !(det > 0.0)) {
      if (level == 0) return false;
      next = next * 2.0f;
      continue;
    }
    const float inv_det = static_cast<float>(1.0 / det);
    const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(ib.step[0]);
    cv::Point2f prev_delta(0.0f, 0.0f);
    for (int it = 0; it < params_.max_iterations; ++it) {
      const Weights w =
          weights_at(next.x - static_cast<float>(hw), next.y - static_cast<float>(hh));
      if (w.x < -border || w.x + padded_width_ >= ib.cols + border || w.y < -border ||
          w.y + h >= ib.rows + border) {
        return false;
      }
      const std::uint8_t* src = ib.ptr<std::uint8_t>(0) + w.y * step + w.x;
      float sb1 = 0.0f;
      float sb2 = 0.0f;
      mismatch(src, step, h, padded_width_, w, ti_.data(), tx_.data(), ty_.data(), row_.data(),
               use_avx2_, sb1, sb2);
      const cv::Point2f delta((g[1] * sb2 - g[2] * sb1) * inv_det,
                              (g[1] * sb1 - g[0] * sb2) * inv_det);
      next += delta;
      if (!std::isfinite(next.x) || !std::isfinite(next.y)) return false;
      if (delta.dot(delta) <= eps_sq) break;
      if (it > 0 && std::abs(delta.x + prev_delta.x) < kOscillationPx &&
          std::abs(delta.y + prev_delta.y) < kOscillationPx) {
        next -= delta * 0.5f;
        break;
      }
      prev_delta = delta;
    }
    if (level > 0) next = next * 2.0f;
  }
  const cv::Mat& base = b.level(0);
  if (!(next.x >= 0.0f && next.y >= 0.0f && next.x <= static_cast<float>(base.cols - 1) &&
        next.y <= static_cast<float>(base.rows - 1))) {
    return false;
  }
  to = next;
  return true;
}

void LucasKanade::track(const ImagePyramid& a, const ImagePyramid& b,
                        std::span<const cv::Point2f> from, std::span<cv::Point2f> to,
                        std::span<std::uint8_t> ok, int max_level) {
  const int level = max_level < 0 ? params_.max_level : std::min(max_level, params_.max_level);
  for (std::size_t i = 0; i < from.size(); ++i) {
    ok[i] = track_point(a, b, from[i], to[i], level) ? 1 : 0;
  }
}

}  // namespace fbpf::core::vision
