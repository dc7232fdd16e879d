#include "core/sim/camera_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "core/common/avx2.hpp"

namespace fbpf::core::sim {

namespace {

constexpr std::size_t kNoiseTableSize = std::size_t{1} << 21;
constexpr int kSpanPx = 8;
constexpr int kMaxImageSide = 4096;

// Spans of a row `w` pixels wide: span k covers pixels [8k, min(8k + 8, w − 1)), the last one
// its end node too.
constexpr int span_count(int w) {
  return (w - 1 + kSpanPx - 1) / kSpanPx;
}
// Rays this close to 90° from the optical axis are treated as not invertible.
constexpr double kMaxRayAngleRad = std::numbers::pi / 2.0 - 1e-3;

// The undistorted normalized coordinates of the ray through pixel (u, v), by the camera model;
// false where there is none: the lens model cannot be inverted there, or the ray is within
// 1e-3 rad of 90° from the axis.
bool pixel_ray(const vision::CameraModel& camera, double u, double v, Eigen::Vector2d& ray) {
  const vision::CameraParams& k = camera.params();
  const cv::Point2d n =
      camera.undistort_normalized({(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px});
  ray = {n.x, n.y};
  return std::isfinite(n.x) && std::isfinite(n.y) &&
         std::atan(std::hypot(n.x, n.y)) < kMaxRayAngleRad;
}

// `n` bilinear samples of a texture level along a line in 16.16 fixed point (texel coordinates,
// 8-bit weights, rounded), times the vignetting gain (fixed point ×256), saturated to 8 bits.
void sample_span(const std::uint8_t* data, std::ptrdiff_t stride, std::int32_t fx, std::int32_t fy,
                 std::int32_t dfx, std::int32_t dfy, const std::uint16_t* vig, std::uint8_t* dst,
                 int n) {
  for (int i = 0; i < n; ++i, fx += dfx, fy += dfy) {
    const int xi = fx >> 16;
    const int yi = fy >> 16;
    const int wx = (fx >> 8) & 0xFF;
    const int wy = (fy >> 8) & 0xFF;
    const std::uint8_t* p = data + yi * stride + xi;
    const int top = (p[0] << 8) + (p[1] - p[0]) * wx;
    const int bottom = (p[stride] << 8) + (p[stride + 1] - p[stride]) * wx;
    const int value = ((top << 8) + (bottom - top) * wy + (1 << 15)) >> 16;
    dst[i] = static_cast<std::uint8_t>(std::min((value * vig[i] + 128) >> 8, 255));
  }
}

// What a frame's rows share: the homography from undistorted normalized coordinates to raster
// coordinates, and the floor pyramid's levels.
struct RowSetup {
  static constexpr int kLevels = 16;
  std::array<float, 9> hm{};
  float max_x = 0.0F;  // level 0's last texel
  float max_y = 0.0F;
  int width = 0;
  int level_offset16 = 0;  // 16·log2(height / resolution)
  int max_level = 0;
  std::array<const std::uint8_t*, kLevels> data{};
  std::array<std::ptrdiff_t, kLevels> step{};
  alignas(32) std::array<float, kLevels> scale{};
  alignas(32) std::array<float, kLevels> offset{};
  alignas(32) std::array<float, kLevels> hi_x{};  // inside the level: x < hi_x
  alignas(32) std::array<float, kLevels> hi_y{};
};

// One image row's slices of the renderer's tables (nodes, spans, pixels).
struct RowTables {
  const float* node_ray_x;  // NaN where there is no ray
  const float* node_ray_y;
  const std::int16_t* span_log16;
  const std::uint16_t* vignette_q8;
};

constexpr float kFixedOne = 65536.0F;  // 16.16 fixed point

// One row: the exact mapping at span nodes (every kSpanPx pixels and the row's last), linear in
// between: the mapping is smooth, and over kSpanPx pixels the error stays below 0.05 camera
// pixels even at the fisheye's edge.
void render_row(const RowSetup& s, const RowTables& t, std::uint8_t* dst) {
  const std::array<float, 9>& hm = s.hm;
  const auto map_node = [&](int k, float& x, float& y) {
    const float a = t.node_ray_x[k];
    const float b = t.node_ray_y[k];
    const float hw = hm[6] * a + hm[7] * b + hm[8];
    if (!(hw > 0.0F)) {
      return false;  // above the horizon, or no ray (NaN)
    }
    const float inv = 1.0F / hw;
    x = (hm[0] * a + hm[1] * b + hm[2]) * inv;
    y = (hm[3] * a + hm[4] * b + hm[5]) * inv;
    return x >= 0.0F && x < s.max_x && y >= 0.0F && y < s.max_y;
  };
  const int w = s.width;
  float x1 = 0.0F;
  float y1 = 0.0F;
  bool in1 = map_node(0, x1, y1);
  for (int k = 0; k < span_count(w); ++k) {
    const int i0 = k * kSpanPx;
    const int i1 = std::min(i0 + kSpanPx, w - 1);
    const float x0 = x1;
    const float y0 = y1;
    const bool in0 = in1;
    in1 = map_node(k + 1, x1, y1);
    const int end = i1 == w - 1 ? w : i1;  // the last span includes its end node
    if (!in0 || !in1) {
      std::fill(dst + i0, dst + end, 0);  // a span touching the horizon or the raster's edge
      continue;
    }
    // The footprint changes slowly: one pyramid level per span, from its first pixel.
    const auto li = static_cast<std::size_t>(
        std::clamp((t.span_log16[k] + s.level_offset16) >> 4, 0, s.max_level));
    // 16.16 fixed point along the span; both ends inside the level keep every pixel between
    // inside, the level's rectangle being convex.
    const float sx0 = x0 * s.scale[li] + s.offset[li];
    const float sy0 = y0 * s.scale[li] + s.offset[li];
    const float sx1 = x1 * s.scale[li] + s.offset[li];
    const float sy1 = y1 * s.scale[li] + s.offset[li];
    if (!(sx0 >= 0.0F && sx0 < s.hi_x[li] && sy0 >= 0.0F && sy0 < s.hi_y[li] && sx1 >= 0.0F &&
          sx1 < s.hi_x[li] && sy1 >= 0.0F && sy1 < s.hi_y[li])) {
      std::fill(dst + i0, dst + end, 0);  // the raster's edge: beyond the margin
      continue;
    }
    const float inv_span = 1.0F / static_cast<float>(i1 - i0);
    sample_span(s.data[li], s.step[li], static_cast<std::int32_t>(sx0 * kFixedOne),
                static_cast<std::int32_t>(sy0 * kFixedOne),
                static_cast<std::int32_t>((sx1 - sx0) * inv_span * kFixedOne),
                static_cast<std::int32_t>((sy1 - sy0) * inv_span * kFixedOne), t.vignette_q8 + i0,
                dst + i0, end - i0);
  }
}

#if FBPF_HAVE_AVX2
// sample_span() for kSpanPx = 8 pixels at once, the same integers lane by lane: the texel pairs
// come from two 32-bit gathers (each reads 2 bytes beyond the pair: the caller leaves room).
FBPF_AVX2_INLINE void sample_span8_avx2(const std::uint8_t* data, std::ptrdiff_t stride,
                                        std::int32_t fx, std::int32_t fy, std::int32_t dfx,
                                        std::int32_t dfy, const std::uint16_t* vig,
                                        std::uint8_t* dst) {
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i x =
      _mm256_add_epi32(_mm256_set1_epi32(fx), _mm256_mullo_epi32(lane, _mm256_set1_epi32(dfx)));
  const __m256i y =
      _mm256_add_epi32(_mm256_set1_epi32(fy), _mm256_mullo_epi32(lane, _mm256_set1_epi32(dfy)));
  const __m256i byte = _mm256_set1_epi32(0xFF);
  const __m256i wx = _mm256_and_si256(_mm256_srai_epi32(x, 8), byte);
  const __m256i wy = _mm256_and_si256(_mm256_srai_epi32(y, 8), byte);
  const __m256i offset =
      _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srai_epi32(y, 16),
                                          _mm256_set1_epi32(static_cast<std::int32_t>(stride))),
                       _mm256_srai_epi32(x, 16));
  const __m256i g0 = _mm256_i32gather_epi32(reinterpret_cast<const int*>(data), offset, 1);
  const __m256i g1 = _mm256_i32gather_epi32(reinterpret_cast<const int*>(data + stride), offset, 1);
  const __m256i p00 = _mm256_and_si256(g0, byte);
  const __m256i p01 = _mm256_and_si256(_mm256_srli_epi32(g0, 8), byte);
  const __m256i p10 = _mm256_and_si256(g1, byte);
  const __m256i p11 = _mm256_and_si256(_mm256_srli_epi32(g1, 8), byte);
  const __m256i top = _mm256_add_epi32(_mm256_slli_epi32(p00, 8),
                                       _mm256_mullo_epi32(_mm256_sub_epi32(p01, p00), wx));
  const __m256i bottom = _mm256_add_epi32(_mm256_slli_epi32(p10, 8),
                                          _mm256_mullo_epi32(_mm256_sub_epi32(p11, p10), wx));
  const __m256i value = _mm256_srai_epi32(
      _mm256_add_epi32(_mm256_add_epi32(_mm256_slli_epi32(top, 8),
                                        _mm256_mullo_epi32(_mm256_sub_epi32(bottom, top), wy)),
                       _mm256_set1_epi32(1 << 15)),
      16);
  const __m256i gain =
      _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(vig)));
  const __m256i out = _mm256_min_epi32(
      _mm256_srai_epi32(_mm256_add_epi32(_mm256_mullo_epi32(value, gain), _mm256_set1_epi32(128)),
                        8),
      _mm256_set1_epi32(255));
  const __m128i words =
      _mm_packus_epi32(_mm256_castsi256_si128(out), _mm256_extracti128_si256(out, 1));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(dst), _mm_packus_epi16(words, words));
}

FBPF_AVX2_INLINE __m256i load8i(const std::int32_t* p) {
  return _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
}

FBPF_AVX2_INLINE void store8i(std::int32_t* p, __m256i v) {
  _mm256_store_si256(reinterpret_cast<__m256i*>(p), v);
}

// render_row() with 8 nodes and then 8 spans at a time: the same float operations in the same
// order lane by lane (no FMA), so the same spans and pixels bit for bit.
FBPF_AVX2 void render_row_avx2(const RowSetup& s, const RowTables& t, std::uint8_t* dst) {
  constexpr std::size_t kSlots = kMaxImageSide / kSpanPx + 16;
  const int w = s.width;
  const int spans = span_count(w);
  // Scratch rows that the loops below fill before they read them: left uninitialized, as zeroing
  // them on every row would cost the renderer time for nothing.
  // NOLINTBEGIN(cppcoreguidelines-pro-type-member-init)
  alignas(32) std::array<float, kSlots> node_x;
  alignas(32) std::array<float, kSlots> node_y;
  alignas(32) std::array<std::int32_t, kSlots> node_in;
  // NOLINTEND(cppcoreguidelines-pro-type-member-init)
  const __m256 zero = _mm256_setzero_ps();
  const __m256 h0 = _mm256_set1_ps(s.hm[0]), h1 = _mm256_set1_ps(s.hm[1]);
  const __m256 h2 = _mm256_set1_ps(s.hm[2]), h3 = _mm256_set1_ps(s.hm[3]);
  const __m256 h4 = _mm256_set1_ps(s.hm[4]), h5 = _mm256_set1_ps(s.hm[5]);
  const __m256 h6 = _mm256_set1_ps(s.hm[6]), h7 = _mm256_set1_ps(s.hm[7]);
  const __m256 h8 = _mm256_set1_ps(s.hm[8]);
  for (int k = 0; k <= spans; k += 8) {
    const auto j = static_cast<std::size_t>(k);
    const __m256 a = _mm256_loadu_ps(t.node_ray_x + j);
    const __m256 b = _mm256_loadu_ps(t.node_ray_y + j);
    const __m256 hw = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(h6, a), _mm256_mul_ps(h7, b)), h8);
    const __m256 inv = _mm256_div_ps(_mm256_set1_ps(1.0F), hw);
    const __m256 x = _mm256_mul_ps(
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(h0, a), _mm256_mul_ps(h1, b)), h2), inv);
    const __m256 y = _mm256_mul_ps(
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(h3, a), _mm256_mul_ps(h4, b)), h5), inv);
    __m256 in = _mm256_cmp_ps(hw, zero, _CMP_GT_OQ);  // false for NaN: no ray
    in = _mm256_and_ps(in, _mm256_cmp_ps(x, zero, _CMP_GE_OQ));
    in = _mm256_and_ps(in, _mm256_cmp_ps(x, _mm256_set1_ps(s.max_x), _CMP_LT_OQ));
    in = _mm256_and_ps(in, _mm256_cmp_ps(y, zero, _CMP_GE_OQ));
    in = _mm256_and_ps(in, _mm256_cmp_ps(y, _mm256_set1_ps(s.max_y), _CMP_LT_OQ));
    _mm256_store_ps(node_x.data() + j, x);
    _mm256_store_ps(node_y.data() + j, y);
    _mm256_store_si256(reinterpret_cast<__m256i*>(node_in.data() + j), _mm256_castps_si256(in));
  }
  // The spans: level, fixed-point start and step, and what to do (0 black, 1 vector, 2 scalar).
  // NOLINTBEGIN(cppcoreguidelines-pro-type-member-init): scratch as node_x above
  alignas(32) std::array<std::int32_t, kSlots> span_level;
  alignas(32) std::array<std::int32_t, kSlots> span_fx;
  alignas(32) std::array<std::int32_t, kSlots> span_fy;
  alignas(32) std::array<std::int32_t, kSlots> span_dfx;
  alignas(32) std::array<std::int32_t, kSlots> span_dfy;
  alignas(32) std::array<std::int32_t, kSlots> span_kind;
  // NOLINTEND(cppcoreguidelines-pro-type-member-init)
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 one = _mm256_set1_ps(kFixedOne);
  for (int k = 0; k < spans; k += 8) {
    const auto j = static_cast<std::size_t>(k);
    const __m256i i0 =
        _mm256_slli_epi32(_mm256_add_epi32(_mm256_set1_epi32(k), lane), 3);  // × kSpanPx
    const __m256i i1 = _mm256_min_epi32(_mm256_add_epi32(i0, _mm256_set1_epi32(kSpanPx)),
                                        _mm256_set1_epi32(w - 1));
    const __m256i li = _mm256_min_epi32(
        _mm256_max_epi32(
            _mm256_srai_epi32(
                _mm256_add_epi32(_mm256_cvtepi16_epi32(_mm_loadu_si128(
                                     reinterpret_cast<const __m128i*>(t.span_log16 + j))),
                                 _mm256_set1_epi32(s.level_offset16)),
                4),
            _mm256_setzero_si256()),
        _mm256_set1_epi32(s.max_level));
    const __m256 scale = _mm256_i32gather_ps(s.scale.data(), li, 4);
    const __m256 offset = _mm256_i32gather_ps(s.offset.data(), li, 4);
    const __m256 hi_x = _mm256_i32gather_ps(s.hi_x.data(), li, 4);
    const __m256 hi_y = _mm256_i32gather_ps(s.hi_y.data(), li, 4);
    const __m256 sx0 =
        _mm256_add_ps(_mm256_mul_ps(_mm256_load_ps(node_x.data() + j), scale), offset);
    const __m256 sy0 =
        _mm256_add_ps(_mm256_mul_ps(_mm256_load_ps(node_y.data() + j), scale), offset);
    const __m256 sx1 =
        _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(node_x.data() + j + 1), scale), offset);
    const __m256 sy1 =
        _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(node_y.data() + j + 1), scale), offset);
    __m256 inside = _mm256_and_ps(_mm256_castsi256_ps(load8i(node_in.data() + j)),
                                  _mm256_castsi256_ps(_mm256_loadu_si256(
                                      reinterpret_cast<const __m256i*>(node_in.data() + j + 1))));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sx0, zero, _CMP_GE_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sx0, hi_x, _CMP_LT_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sy0, zero, _CMP_GE_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sy0, hi_y, _CMP_LT_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sx1, zero, _CMP_GE_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sx1, hi_x, _CMP_LT_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sy1, zero, _CMP_GE_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(sy1, hi_y, _CMP_LT_OQ));
    // The vector sampler reads 4 bytes per texel pair: 2 texels of room on the right.
    const __m256 room = _mm256_sub_ps(hi_x, _mm256_set1_ps(2.0F));
    const __m256i full = _mm256_cmpeq_epi32(_mm256_sub_epi32(i1, i0), _mm256_set1_epi32(kSpanPx));
    const __m256 vector = _mm256_and_ps(
        _mm256_and_ps(inside, _mm256_castsi256_ps(full)),
        _mm256_and_ps(_mm256_cmp_ps(sx0, room, _CMP_LT_OQ), _mm256_cmp_ps(sx1, room, _CMP_LT_OQ)));
    // inside → 2, then vector → 1 (2 − 1).
    const __m256i kind =
        _mm256_add_epi32(_mm256_and_si256(_mm256_castps_si256(inside), _mm256_set1_epi32(2)),
                         _mm256_castps_si256(vector));
    const __m256 inv_span =
        _mm256_div_ps(_mm256_set1_ps(1.0F), _mm256_cvtepi32_ps(_mm256_sub_epi32(i1, i0)));
    store8i(span_level.data() + j, li);
    store8i(span_kind.data() + j, kind);
    store8i(span_fx.data() + j, _mm256_cvttps_epi32(_mm256_mul_ps(sx0, one)));
    store8i(span_fy.data() + j, _mm256_cvttps_epi32(_mm256_mul_ps(sy0, one)));
    store8i(span_dfx.data() + j, _mm256_cvttps_epi32(_mm256_mul_ps(
                                     _mm256_mul_ps(_mm256_sub_ps(sx1, sx0), inv_span), one)));
    store8i(span_dfy.data() + j, _mm256_cvttps_epi32(_mm256_mul_ps(
                                     _mm256_mul_ps(_mm256_sub_ps(sy1, sy0), inv_span), one)));
  }
  for (int k = 0; k < spans; ++k) {
    const auto j = static_cast<std::size_t>(k);
    const int i0 = k * kSpanPx;
    const int end = k + 1 == spans ? w : i0 + kSpanPx;  // the last span includes its end node
    const auto li = static_cast<std::size_t>(span_level[j]);
    switch (span_kind[j]) {
      case 1:
        sample_span8_avx2(s.data[li], s.step[li], span_fx[j], span_fy[j], span_dfx[j], span_dfy[j],
                          t.vignette_q8 + i0, dst + i0);
        break;
      case 2:
        sample_span(s.data[li], s.step[li], span_fx[j], span_fy[j], span_dfx[j], span_dfy[j],
                    t.vignette_q8 + i0, dst + i0, end - i0);
        break;
      default:
        std::fill(dst + i0, dst + end, 0);
        break;
    }
  }
}
#endif

}  // namespace

CameraPose camera_pose(const Eigen::Vector3d& position_m, const Mat3& R_world_body,
                       const Mat3& R_camera_body) {
  return {.position_m = position_m, .R_world_camera = R_world_body * R_camera_body.transpose()};
}

Expected<void> validate(const PhotometricOptions& photometric) {
  if (!(photometric.noise_sigma >= 0.0 && photometric.noise_sigma <= 40.0)) {
    return make_error("noise_sigma must be in [0, 40] grey levels", "noise_sigma");
  }
  if (!(photometric.gain > 0.0 && photometric.gain <= 4.0)) {
    return make_error("gain must be in (0, 4]", "gain");
  }
  if (!(photometric.vignetting >= 0.0 && photometric.vignetting < 1.0)) {
    return make_error("vignetting must be in [0, 1)", "vignetting");
  }
  if (!(photometric.blur_sigma_px >= 0.0 && photometric.blur_sigma_px <= 10.0)) {
    return make_error("blur_sigma_px must be in [0, 10]", "blur_sigma_px");
  }
  if (photometric.field != vision::Field::kProgressive &&
      photometric.field != vision::Field::kInterlaced) {
    return make_error("field: the renderer renders whole frames, progressive or interlaced",
                      "field");
  }
  return {};
}

Expected<std::shared_ptr<const RenderGeometry>> RenderGeometry::create(
    const vision::CameraModel& camera, const PhotometricOptions& photometric) {
  if (camera.width_px() > kMaxImageSide || camera.height_px() > kMaxImageSide) {
    return make_error("camera image size must be in 1..4096 pixels");
  }
  if (auto ok = validate(photometric); !ok) {
    return Unexpected(ok.error());
  }
  return std::shared_ptr<const RenderGeometry>(new RenderGeometry(camera, photometric));
}

RenderGeometry::RenderGeometry(const vision::CameraModel& camera,
                               const PhotometricOptions& photometric)
    : camera_(camera), gain_(photometric.gain), vignetting_(photometric.vignetting) {
  const vision::CameraParams& k = camera.params();
  const int w = k.width_px;
  const int h = k.height_px;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  nodes_per_row_ = (span_count(w) + 1 + 7) / 8 * 8;
  const std::size_t nodes = static_cast<std::size_t>(nodes_per_row_) * static_cast<std::size_t>(h);
  node_ray_x_.assign(nodes, std::numeric_limits<float>::quiet_NaN());
  node_ray_y_.assign(nodes, std::numeric_limits<float>::quiet_NaN());
  span_log16_.assign(nodes, 0);
  vignette_q8_.resize(n);
  const double corner2 = std::pow(std::max(k.cx_px, w - 1 - k.cx_px), 2) +
                         std::pow(std::max(k.cy_px, h - 1 - k.cy_px), 2);
  // Each node's ray, and its footprint from its right and lower neighbours' rays: rays are
  // solved at those points of the (w + 1) × (h + 1) grid of pixel positions, two rows at a time.
  struct GridRay {
    Eigen::Vector2d ray = Eigen::Vector2d::Zero();
    bool ok = false;
  };
  std::vector<GridRay> row(static_cast<std::size_t>(w) + 1);
  std::vector<GridRay> below(row.size());
  // Only the nodes and their right neighbours are solved: nothing else reads a ray.
  const auto is_node = [w](int c) { return c % kSpanPx == 0 || c == w - 1; };
  const auto solve_row = [&](int r, std::vector<GridRay>& out) {
    for (int c = 0; c <= w; ++c) {
      if (is_node(c) || (c > 0 && is_node(c - 1))) {
        GridRay& g = out[static_cast<std::size_t>(c)];
        g.ok = pixel_ray(camera, c, r, g.ray);
      }
    }
  };
  solve_row(0, row);
  for (int r = 0; r < h; ++r) {
    solve_row(r + 1, below);
    for (int c = 0; c < w; ++c) {
      const std::size_t i =
          static_cast<std::size_t>(r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(c);
      // Node k sits at pixel min(8k, w − 1).
      if (is_node(c)) {
        const GridRay& g = row[static_cast<std::size_t>(c)];
        const Eigen::Vector2d& ray = g.ray;
        const bool ok = g.ok;
        const std::size_t node =
            static_cast<std::size_t>(r) * static_cast<std::size_t>(nodes_per_row_) +
            static_cast<std::size_t>(c % kSpanPx == 0 ? c / kSpanPx : span_count(w));
        if (ok) {
          node_ray_x_[node] = static_cast<float>(ray.x());
          node_ray_y_[node] = static_cast<float>(ray.y());
        }
        // At unit height, level, the ray meets the floor at its normalized coordinates: the
        // footprint is the distance to the neighbours' floor points.
        const GridRay& right = row[static_cast<std::size_t>(c) + 1];
        const GridRay& down = below[static_cast<std::size_t>(c)];
        double footprint = 1e3;
        if (ok && right.ok && down.ok) {
          footprint = std::max((right.ray - ray).norm(), (down.ray - ray).norm());
        }
        span_log16_[node] = static_cast<std::int16_t>(
            std::clamp(std::lround(16.0 * std::log2(footprint)), -32000L, 32000L));
      }
      const double rho2 = (std::pow(c - k.cx_px, 2) + std::pow(r - k.cy_px, 2)) / corner2;
      const double fall_off = 1.0 - photometric.vignetting * rho2;
      vignette_q8_[i] =
          static_cast<std::uint16_t>(std::lround(256.0 * photometric.gain * fall_off));
    }
    std::swap(row, below);
  }
}

Expected<CameraRenderer> CameraRenderer::create(std::shared_ptr<const RenderGeometry> geometry,
                                                const PhotometricOptions& photometric,
                                                std::uint64_t noise_seed) {
  if (!geometry) {
    return make_error("the renderer needs its camera's RenderGeometry");
  }
  if (auto ok = validate(photometric); !ok) {
    return Unexpected(ok.error());
  }
  if (photometric.gain != geometry->gain() || photometric.vignetting != geometry->vignetting()) {
    return make_error("the RenderGeometry was built for another gain or vignetting", "gain");
  }
  return CameraRenderer(std::move(geometry), photometric, noise_seed);
}

Expected<CameraRenderer> CameraRenderer::create(const vision::CameraModel& camera,
                                                const PhotometricOptions& photometric,
                                                std::uint64_t noise_seed) {
  auto geometry = RenderGeometry::create(camera, photometric);
  if (!geometry) {
    return Unexpected(geometry.error());
  }
  return create(std::move(*geometry), photometric, noise_seed);
}

CameraRenderer::CameraRenderer(std::shared_ptr<const RenderGeometry> geometry,
                               const PhotometricOptions& photometric, std::uint64_t noise_seed)
    : geometry_(std::move(geometry)),
      photometric_(photometric),
      use_avx2_(simd::cpu_has_avx2()),
      rng_(noise_seed) {
  // The table's draws from OpenCV's Gaussian generator (Ziggurat, a few ns a sample: the
  // standard library's took a tenth of a trial), seeded from the noise seed; rounded to whole
  // grey levels; the parts saturate at 255.
  cv::RNG gaussian(rng_());
  cv::Mat draws(1, static_cast<int>(kNoiseTableSize), CV_32FC1);
  gaussian.fill(draws, cv::RNG::NORMAL, 0.0, photometric.noise_sigma);
  cv::Mat levels;
  draws.convertTo(levels, CV_16SC1);  // rounded to nearest
  const cv::Mat positive = cv::max(levels, 0);
  const cv::Mat negative = cv::max(-levels, 0);
  positive.convertTo(noise_plus_, CV_8UC1);
  negative.convertTo(noise_minus_, CV_8UC1);
}

void CameraRenderer::render_rows(const FloorMap& floor, const CameraPose& pose, int first_row,
                                 int row_step, cv::Mat& out) const {
  // Homography from undistorted normalized coordinates (a, b, 1) to raster coordinates: the ray
  // d = R·(a, b, 1) meets the floor at C + t·d with t = −C_z / d_z; W = −d_z > 0 looks down.
  const Eigen::Vector3d& c = pose.position_m;
  Mat3 to_world_homogeneous;
  to_world_homogeneous << c.z(), 0.0, -c.x(),  //
      0.0, c.z(), -c.y(),                      //
      0.0, 0.0, -1.0;
  const double res = floor.resolution_m();
  const double m = floor.margin_m();
  Mat3 to_raster;
  to_raster << 1.0 / res, 0.0, m / res - 0.5,                 //
      0.0, -1.0 / res, (floor.size_m().y() + m) / res - 0.5,  //
      0.0, 0.0, 1.0;
  const Mat3 hd = to_raster * to_world_homogeneous * pose.R_world_camera;
  RowSetup setup;
  for (int i = 0; i < 9; ++i) {
    setup.hm[static_cast<std::size_t>(i)] = static_cast<float>(hd(i / 3, i % 3));
  }
  const std::vector<cv::Mat>& levels = floor.levels();
  const int level_count = std::min(static_cast<int>(levels.size()), RowSetup::kLevels);
  for (int l = 0; l < level_count; ++l) {
    const auto i = static_cast<std::size_t>(l);
    const cv::Mat& lm = levels[i];
    const auto s = static_cast<float>(1.0 / static_cast<double>(1 << l));
    setup.data[i] = lm.data;
    setup.step[i] = static_cast<std::ptrdiff_t>(lm.step[0]);
    // Level l pixel j covers level-0 pixels [2^l·j, 2^l·(j+1)): x_l = (x + 0.5)/2^l − 0.5.
    setup.scale[i] = s;
    setup.offset[i] = 0.5F * s - 0.5F;
    // Inside a level: less its last texel, and a margin against rounding.
    setup.hi_x[i] = static_cast<float>(lm.cols - 1) - 1e-2F;
    setup.hi_y[i] = static_cast<float>(lm.rows - 1) - 1e-2F;
  }
  setup.max_level = level_count - 1;
  setup.max_x = static_cast<float>(levels.front().cols - 1);
  setup.max_y = static_cast<float>(levels.front().rows - 1);
  const double height_px = std::max(c.z(), 1e-6) / res;
  setup.level_offset16 = static_cast<int>(std::lround(16.0 * std::log2(height_px)));
  const RenderGeometry& geo = *geometry_;
  setup.width = geo.camera().width_px();
  for (int r = first_row; r < geo.camera().height_px(); r += row_step) {
    const std::size_t row0 = static_cast<std::size_t>(r) * static_cast<std::size_t>(setup.width);
    const std::size_t node0 =
        static_cast<std::size_t>(r) * static_cast<std::size_t>(geo.nodes_per_row_);
    const RowTables row{geo.node_ray_x_.data() + node0, geo.node_ray_y_.data() + node0,
                        geo.span_log16_.data() + node0, geo.vignette_q8_.data() + row0};
#if FBPF_HAVE_AVX2
    if (use_avx2_) {
      render_row_avx2(setup, row, out.ptr<std::uint8_t>(r));
      continue;
    }
#endif
    render_row(setup, row, out.ptr<std::uint8_t>(r));
  }
}

void CameraRenderer::render(const FloorMap& floor, const CameraPose& pose,
                            const CameraPose& odd_field, cv::Mat& out) {
  out.create(camera().height_px(), camera().width_px(), CV_8UC1);
  if (photometric_.field == vision::Field::kInterlaced) {
    render_rows(floor, pose, 0, 2, out);
    render_rows(floor, odd_field, 1, 2, out);
  } else {
    render_rows(floor, pose, 0, 1, out);
  }
  if (photometric_.blur_sigma_px > 0.0) {
    cv::GaussianBlur(out, blur_scratch_, cv::Size(), photometric_.blur_sigma_px);
    blur_scratch_.copyTo(out);
  }
  if (photometric_.noise_sigma > 0.0) {
    const std::size_t n = out.total();
    std::uniform_int_distribution<std::size_t> offset(0, kNoiseTableSize - n);
    const int first = static_cast<int>(offset(rng_));
    const cv::Range span(first, first + static_cast<int>(n));
    cv::Mat flat = out.reshape(1, 1);
    cv::add(flat, noise_plus_.colRange(span), flat);
    cv::subtract(flat, noise_minus_.colRange(span), flat);
  }
}

}  // namespace fbpf::core::sim
