#include "core/vision/lucas_kanade.hpp"

#include <cmath>

#include <opencv2/core/hal/intrin.hpp>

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
};

Weights weights_at(float ox, float oy) {
  Weights w;
  const float fx = std::floor(ox);
  const float fy = std::floor(oy);
  w.x = static_cast<int>(fx);
  w.y = static_cast<int>(fy);
  const float a = ox - fx;
  const float b = oy - fy;
  const int i01 = static_cast<int>(std::lround(a * (1.0f - b) * kWeightOne));
  const int i10 = static_cast<int>(std::lround((1.0f - a) * b * kWeightOne));
  const int i11 = static_cast<int>(std::lround(a * b * kWeightOne));
  const int i00 = kWeightOne - i01 - i10 - i11;
  w.w00 = cv::v_setall_u16(static_cast<std::uint16_t>(i00));
  w.w01 = cv::v_setall_u16(static_cast<std::uint16_t>(i01));
  w.w10 = cv::v_setall_u16(static_cast<std::uint16_t>(i10));
  w.w11 = cv::v_setall_u16(static_cast<std::uint16_t>(i11));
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

}  // namespace

int LucasKanade::border_px(const LkParams& params) {
  // Reads reach half a window plus the 8-lane padding and the bilinear neighbour beyond a point
  // that may itself sit half a window outside the image.
  const int half = std::max(params.window_width_px, params.window_height_px) / 2;
  return 2 * half + 2 * kLanes + 2;
}

void LucasKanade::allocate(const LkParams& params) {
  params_ = params;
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
    const double g11 = g[0];
    const double g12 = g[1];
    const double g22 = g[2];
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
      cv::v_float32x4 b1 = cv::v_setzero_f32();
      cv::v_float32x4 b2 = cv::v_setzero_f32();
      for (int r = 0; r < h; ++r) {
        sample_row(src + r * step, src + (r + 1) * step, padded_width_, w, row_.data());
        const std::int16_t* ti = ti_.data() + r * padded_width_;
        const std::int16_t* tx = tx_.data() + r * padded_width_;
        const std::int16_t* ty = ty_.data() + r * padded_width_;
        cv::v_int32x4 s1 = cv::v_setzero_s32();
        cv::v_int32x4 s2 = cv::v_setzero_s32();
        for (int c = 0; c < padded_width_; c += kLanes) {
          const cv::v_int16x8 diff = cv::v_load(row_.data() + c) - cv::v_load(ti + c);
          s1 = s1 + cv::v_dotprod(diff, cv::v_load(tx + c));
          s2 = s2 + cv::v_dotprod(diff, cv::v_load(ty + c));
        }
        b1 = b1 + cv::v_cvt_f32(s1);
        b2 = b2 + cv::v_cvt_f32(s2);
      }
      const float sb1 = cv::v_reduce_sum(b1);
      const float sb2 = cv::v_reduce_sum(b2);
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
