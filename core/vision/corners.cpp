#include "core/vision/corners.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core/hal/intrin.hpp>

#include "core/common/avx2.hpp"

namespace fbpf::core::vision {

namespace {

// cv::cornerMinEigenVal's scale for 8-bit input, ksize 3, blockSize 3: 1 / (2^(3-1) · 3 · 255).
constexpr float kSobelScale = 1.0f / (4.0f * 3.0f * 255.0f);
// Candidates kept per frame: at most one local maximum per 2x2 block.
constexpr int kCandidateDivisor = 4;
// Share of the strongest corner above which the first selection pass looks.
constexpr float kFirstPassFraction = 0.2f;

bool stronger(const Corner& a, const Corner& b) {
  // Heap order: a < b when a is weaker; ties broken by position for a deterministic order.
  if (a.strength != b.strength) return a.strength < b.strength;
  if (a.y_px != b.y_px) return a.y_px > b.y_px;
  return a.x_px > b.x_px;
}

#if FBPF_HAVE_AVX2
using simd::widen16;
using simd::widen8;

// a·b of 16 int16 lanes as 16 int32 in order: the 64-bit quarters are reordered first, since
// the unpacks work within 128-bit halves.
FBPF_AVX2_INLINE void store_products16(__m256i a, __m256i b, std::int32_t* out) {
  const __m256i ap = _mm256_permute4x64_epi64(a, 0xD8);
  const __m256i bp = _mm256_permute4x64_epi64(b, 0xD8);
  const __m256i lo = _mm256_mullo_epi16(ap, bp);
  const __m256i hi = _mm256_mulhi_epi16(ap, bp);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), _mm256_unpacklo_epi16(lo, hi));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + 8), _mm256_unpackhi_epi16(lo, hi));
}

FBPF_AVX2_INLINE void store_products8(__m128i a, __m128i b, std::int32_t* out) {
  const __m128i lo = _mm_mullo_epi16(a, b);
  const __m128i hi = _mm_mulhi_epi16(a, b);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm_unpacklo_epi16(lo, hi));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 4), _mm_unpackhi_epi16(lo, hi));
}

FBPF_AVX2_INLINE __m256i at8(const std::int32_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

FBPF_AVX2_INLINE __m128i at4(const std::int32_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

FBPF_AVX2_INLINE __m256 box8(const std::int32_t* p) {
  return _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_add_epi32(at8(p), at8(p + 1)), at8(p + 2)));
}

FBPF_AVX2_INLINE __m128 box4(const std::int32_t* p) {
  return _mm_cvtepi32_ps(_mm_add_epi32(_mm_add_epi32(at4(p), at4(p + 1)), at4(p + 2)));
}

// compute_strength() with 256-bit vectors: the same integers and, lane by lane, the same float
// operations in the same order (no FMA), so the same map bit for bit. Returns the largest
// strength inside the border (at least 0).
FBPF_AVX2 float strength_avx2(const std::uint8_t* image, std::ptrdiff_t step, int w, int h, int pw,
                              int b, std::int32_t* ring, std::int32_t* vsum, float* out0,
                              std::ptrdiff_t out_step) {
  const std::size_t plane = static_cast<std::size_t>(pw);
  const float scale_sq = kSobelScale * kSobelScale;
  __m256 best8 = _mm256_setzero_ps();
  float best = 0.0f;
  for (int r = -1; r <= h; ++r) {
    std::int32_t* slot = ring + static_cast<std::size_t>((r + 3) % 3) * 3 * plane;
    const std::uint8_t* m = image + r * step;
    const std::uint8_t* u = m - step;
    const std::uint8_t* d = m + step;
    int i = 0;
    for (; i + 16 <= pw; i += 16) {
      const int x = i - 1;
      const __m256i ul = widen16(u + x - 1), uc = widen16(u + x), ur = widen16(u + x + 1);
      const __m256i ml = widen16(m + x - 1), mr = widen16(m + x + 1);
      const __m256i dl = widen16(d + x - 1), dc = widen16(d + x), dr = widen16(d + x + 1);
      const __m256i gx =
          _mm256_sub_epi16(_mm256_add_epi16(_mm256_add_epi16(ur, _mm256_add_epi16(mr, mr)), dr),
                           _mm256_add_epi16(_mm256_add_epi16(ul, _mm256_add_epi16(ml, ml)), dl));
      const __m256i gy =
          _mm256_sub_epi16(_mm256_add_epi16(_mm256_add_epi16(dl, _mm256_add_epi16(dc, dc)), dr),
                           _mm256_add_epi16(_mm256_add_epi16(ul, _mm256_add_epi16(uc, uc)), ur));
      store_products16(gx, gx, slot + i);
      store_products16(gx, gy, slot + plane + static_cast<std::size_t>(i));
      store_products16(gy, gy, slot + 2 * plane + static_cast<std::size_t>(i));
    }
    for (; i < pw; i += 8) {
      const int x = i - 1;
      const __m128i ul = widen8(u + x - 1), uc = widen8(u + x), ur = widen8(u + x + 1);
      const __m128i ml = widen8(m + x - 1), mr = widen8(m + x + 1);
      const __m128i dl = widen8(d + x - 1), dc = widen8(d + x), dr = widen8(d + x + 1);
      const __m128i gx = _mm_sub_epi16(_mm_add_epi16(_mm_add_epi16(ur, _mm_add_epi16(mr, mr)), dr),
                                       _mm_add_epi16(_mm_add_epi16(ul, _mm_add_epi16(ml, ml)), dl));
      const __m128i gy = _mm_sub_epi16(_mm_add_epi16(_mm_add_epi16(dl, _mm_add_epi16(dc, dc)), dr),
                                       _mm_add_epi16(_mm_add_epi16(ul, _mm_add_epi16(uc, uc)), ur));
      store_products8(gx, gx, slot + i);
      store_products8(gx, gy, slot + plane + static_cast<std::size_t>(i));
      store_products8(gy, gy, slot + 2 * plane + static_cast<std::size_t>(i));
    }
    if (r < 1) continue;
    const int y = r - 1;
    const std::int32_t* s0 = ring + static_cast<std::size_t>((r + 1) % 3) * 3 * plane;
    const std::int32_t* s1 = ring + static_cast<std::size_t>((r + 2) % 3) * 3 * plane;
    for (std::size_t k = 0; k < 3 * plane; k += 8) {
      _mm256_storeu_si256(
          reinterpret_cast<__m256i*>(vsum + k),
          _mm256_add_epi32(_mm256_add_epi32(at8(s0 + k), at8(s1 + k)), at8(slot + k)));
    }
    const std::int32_t* vxx = vsum;
    const std::int32_t* vxy = vsum + plane;
    const std::int32_t* vyy = vsum + 2 * plane;
    float* out = out0 + y * out_step;
    int x = 0;
    for (; x + 8 <= w; x += 8) {
      const __m256 a = _mm256_mul_ps(box8(vxx + x), _mm256_set1_ps(0.5f));
      const __m256 c = _mm256_mul_ps(box8(vyy + x), _mm256_set1_ps(0.5f));
      const __m256 bxy = box8(vxy + x);
      const __m256 ac = _mm256_sub_ps(a, c);
      const __m256 e = _mm256_sub_ps(
          _mm256_add_ps(a, c),
          _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(ac, ac), _mm256_mul_ps(bxy, bxy))));
      _mm256_storeu_ps(out + x, _mm256_mul_ps(e, _mm256_set1_ps(scale_sq)));
    }
    for (; x < w; x += 4) {
      const __m128 a = _mm_mul_ps(box4(vxx + x), _mm_set1_ps(0.5f));
      const __m128 c = _mm_mul_ps(box4(vyy + x), _mm_set1_ps(0.5f));
      const __m128 bxy = box4(vxy + x);
      const __m128 ac = _mm_sub_ps(a, c);
      const __m128 e = _mm_sub_ps(
          _mm_add_ps(a, c), _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(ac, ac), _mm_mul_ps(bxy, bxy))));
      _mm_storeu_ps(out + x, _mm_mul_ps(e, _mm_set1_ps(scale_sq)));
    }
    if (y >= b && y < h - b) {
      int k = b;
      for (; k + 8 <= w - b; k += 8)
        best8 = _mm256_max_ps(best8, _mm256_loadu_ps(out + k));
      for (; k < w - b; ++k)
        best = std::max(best, out[k]);
    }
  }
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, best8);
  for (const float v : lanes)
    best = std::max(best, v);
  return best;
}
#endif

}  // namespace

void CornerDetector::SpatialGrid::allocate(cv::Size size, double min_distance_px, int capacity) {
  min_distance_sq = min_distance_px * min_distance_px;
  cell_px = std::max(1.0, min_distance_px / std::sqrt(2.0));
  cols = static_cast<int>(std::ceil(size.width / cell_px)) + 1;
  rows = static_cast<int>(std::ceil(size.height / cell_px)) + 1;
  reach = static_cast<int>(std::ceil(min_distance_px / cell_px));
  head.assign(static_cast<std::size_t>(cols * rows), -1);
  next.assign(static_cast<std::size_t>(capacity), -1);
  points.reserve(static_cast<std::size_t>(capacity));
}

void CornerDetector::SpatialGrid::clear() {
  std::fill(head.begin(), head.end(), -1);
  points.clear();
}

bool CornerDetector::SpatialGrid::near(float x, float y) const {
  if (min_distance_sq <= 0.0) return false;
  const int cx = static_cast<int>(static_cast<double>(x) / cell_px);
  const int cy = static_cast<int>(static_cast<double>(y) / cell_px);
  for (int gy = std::max(0, cy - reach); gy <= std::min(rows - 1, cy + reach); ++gy) {
    for (int gx = std::max(0, cx - reach); gx <= std::min(cols - 1, cx + reach); ++gx) {
      for (int i = head[static_cast<std::size_t>(gy * cols + gx)]; i >= 0;
           i = next[static_cast<std::size_t>(i)]) {
        const double dx = static_cast<double>(points[static_cast<std::size_t>(i)].x - x);
        const double dy = static_cast<double>(points[static_cast<std::size_t>(i)].y - y);
        if (dx * dx + dy * dy < min_distance_sq) return true;
      }
    }
  }
  return false;
}

void CornerDetector::SpatialGrid::add(float x, float y) {
  if (min_distance_sq <= 0.0 || points.size() >= next.size()) return;
  const int cx = std::clamp(static_cast<int>(static_cast<double>(x) / cell_px), 0, cols - 1);
  const int cy = std::clamp(static_cast<int>(static_cast<double>(y) / cell_px), 0, rows - 1);
  const int index = static_cast<int>(points.size());
  points.emplace_back(x, y);
  int& h = head[static_cast<std::size_t>(cy * cols + cx)];
  next[static_cast<std::size_t>(index)] = h;
  h = index;
}

void CornerDetector::allocate(cv::Size size, const CornerParams& params, int max_blocked,
                              int max_corners) {
  params_ = params;
  size_ = size;
#if FBPF_HAVE_AVX2
  use_avx2_ = simd::cpu_has_avx2();
#endif
  // Vector loops run over whole groups of 8 columns: rows are padded.
  padded_width_ = (size.width + 8 + 7) / 8 * 8;
  strength_storage_.create(size.height, padded_width_, CV_32FC1);
  strength_storage_.setTo(0);
  strength_ = strength_storage_(cv::Rect(0, 0, size.width, size.height));
  ring_.assign(static_cast<std::size_t>(3 * 3 * padded_width_), 0);
  vsum_.assign(static_cast<std::size_t>(3 * padded_width_), 0);
  candidates_.clear();
  candidates_.reserve(static_cast<std::size_t>(size.area() / kCandidateDivisor + 1));
  const int cells = params.grid_cols * params.grid_rows;
  cell_best_.assign(static_cast<std::size_t>(cells), Corner{});
  cell_blocked_.assign(static_cast<std::size_t>(cells), 0);
  grid_.allocate(size, params.min_distance_px, max_blocked + max_corners);
}

void CornerDetector::compute_strength(const cv::Mat& image) {
  const int w = size_.width;
  const int h = size_.height;
  const int pw = padded_width_;  // columns -1 .. w (+ padding), index i = x + 1
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(image.step[0]);
  const int b = params_.border_px;
#if FBPF_HAVE_AVX2
  if (use_avx2_) {
    max_strength_ =
        strength_avx2(image.ptr<std::uint8_t>(0), step, w, h, pw, b, ring_.data(), vsum_.data(),
                      strength_storage_.ptr<float>(0),
                      static_cast<std::ptrdiff_t>(strength_storage_.step[0] / sizeof(float)));
    return;
  }
#endif
  const cv::v_float32x4 half = cv::v_setall_f32(0.5f);
  const cv::v_float32x4 scale_sq = cv::v_setall_f32(kSobelScale * kSobelScale);
  cv::v_float32x4 best = cv::v_setzero_f32();
  const std::size_t plane = static_cast<std::size_t>(pw);
  // Row r's products go to ring slot (r + 3) % 3; output row y needs rows y-1, y, y+1.
  for (int r = -1; r <= h; ++r) {
    std::int32_t* slot = ring_.data() + static_cast<std::size_t>((r + 3) % 3) * 3 * plane;
    const std::uint8_t* m = image.ptr<std::uint8_t>(0) + r * step;
    const std::uint8_t* u = m - step;
    const std::uint8_t* d = m + step;
    for (int i = 0; i < pw; i += 8) {
      const int x = i - 1;
      const auto load = [](const std::uint8_t* p) {
        return cv::v_reinterpret_as_s16(cv::v_load_expand(p));
      };
      const cv::v_int16x8 ul = load(u + x - 1), uc = load(u + x), ur = load(u + x + 1);
      const cv::v_int16x8 ml = load(m + x - 1), mr = load(m + x + 1);
      const cv::v_int16x8 dl = load(d + x - 1), dc = load(d + x), dr = load(d + x + 1);
      const cv::v_int16x8 gx = (ur + mr + mr + dr) - (ul + ml + ml + dl);
      const cv::v_int16x8 gy = (dl + dc + dc + dr) - (ul + uc + uc + ur);
      cv::v_int32x4 lo, hi;
      cv::v_mul_expand(gx, gx, lo, hi);
      cv::v_store(slot + i, lo);
      cv::v_store(slot + i + 4, hi);
      cv::v_mul_expand(gx, gy, lo, hi);
      cv::v_store(slot + plane + static_cast<std::size_t>(i), lo);
      cv::v_store(slot + plane + static_cast<std::size_t>(i) + 4, hi);
      cv::v_mul_expand(gy, gy, lo, hi);
      cv::v_store(slot + 2 * plane + static_cast<std::size_t>(i), lo);
      cv::v_store(slot + 2 * plane + static_cast<std::size_t>(i) + 4, hi);
    }
    if (r < 1) continue;
    const int y = r - 1;
    const std::int32_t* s0 = ring_.data() + static_cast<std::size_t>((r + 1) % 3) * 3 * plane;
    const std::int32_t* s1 = ring_.data() + static_cast<std::size_t>((r + 2) % 3) * 3 * plane;
    const std::int32_t* s2 = slot;
    std::int32_t* v = vsum_.data();
    for (std::size_t i = 0; i < 3 * plane; i += 4) {
      cv::v_store(v + i, cv::v_load(s0 + i) + cv::v_load(s1 + i) + cv::v_load(s2 + i));
    }
    const std::int32_t* vxx = v;
    const std::int32_t* vxy = v + plane;
    const std::int32_t* vyy = v + 2 * plane;
    float* out = strength_storage_.ptr<float>(y);
    for (int x = 0; x < w; x += 4) {
      const auto box = [x](const std::int32_t* p) {
        return cv::v_cvt_f32(cv::v_load(p + x) + cv::v_load(p + x + 1) + cv::v_load(p + x + 2));
      };
      const cv::v_float32x4 a = box(vxx) * half;
      const cv::v_float32x4 c = box(vyy) * half;
      const cv::v_float32x4 bxy = box(vxy);
      const cv::v_float32x4 e = (a + c) - cv::v_sqrt((a - c) * (a - c) + bxy * bxy);
      cv::v_store(out + x, e * scale_sq);
    }
    if (y >= b && y < h - b) {
      int x = b;
      for (; x + 4 <= w - b; x += 4)
        best = cv::v_max(best, cv::v_load(out + x));
      float tail = cv::v_reduce_max(best);
      for (; x < w - b; ++x)
        tail = std::max(tail, out[x]);
      best = cv::v_setall_f32(tail);
    }
  }
  max_strength_ = cv::v_reduce_max(best);
}

void CornerDetector::collect_candidates(float threshold) {
  candidates_.clear();
  const int b = std::max(1, params_.border_px);
  const std::size_t capacity = candidates_.capacity();
  const cv::v_float32x4 thr = cv::v_setall_f32(threshold);
  for (int y = b; y < size_.height - b; ++y) {
    const float* up = strength_.ptr<float>(y - 1);
    const float* row = strength_.ptr<float>(y);
    const float* dn = strength_.ptr<float>(y + 1);
    int x0 = b;
    // Four pixels at a time: a local maximum is at least each of its 8 neighbours (the scalar
    // tail below says the same one pixel at a time).
    for (; x0 + 4 <= size_.width - b; x0 += 4) {
      const cv::v_float32x4 v = cv::v_load(row + x0);
      const cv::v_float32x4 above = v > thr;
      if (!cv::v_check_any(above)) continue;
      const cv::v_float32x4 side = cv::v_max(cv::v_load(row + x0 - 1), cv::v_load(row + x0 + 1));
      const cv::v_float32x4 top = cv::v_max(cv::v_max(cv::v_load(up + x0 - 1), cv::v_load(up + x0)),
                                            cv::v_load(up + x0 + 1));
      const cv::v_float32x4 bottom = cv::v_max(
          cv::v_max(cv::v_load(dn + x0 - 1), cv::v_load(dn + x0)), cv::v_load(dn + x0 + 1));
      const cv::v_float32x4 peak = above & (v >= cv::v_max(side, cv::v_max(top, bottom)));
      for (int mask = cv::v_signmask(peak); mask != 0; mask &= mask - 1) {
        const int x = x0 + __builtin_ctz(static_cast<unsigned>(mask));
        if (candidates_.size() == capacity) return;
        candidates_.push_back({row[x], static_cast<float>(x), static_cast<float>(y)});
      }
    }
    for (int x = x0; x < size_.width - b; ++x) {
      const float v = row[x];
      if (!(v > threshold)) continue;
      if (v < row[x - 1] || v < row[x + 1] || v < up[x - 1] || v < up[x] || v < up[x + 1] ||
          v < dn[x - 1] || v < dn[x] || v < dn[x + 1]) {
        continue;
      }
      if (candidates_.size() == capacity) return;
      candidates_.push_back({v, static_cast<float>(x), static_cast<float>(y)});
    }
  }
}

int CornerDetector::select(std::span<const cv::Point2f> blocked, int max_new,
                           std::span<Corner> out) {
  max_new = std::min(max_new, static_cast<int>(out.size()));
  if (max_new <= 0) return 0;
  grid_.clear();
  for (const cv::Point2f& p : blocked)
    grid_.add(p.x, p.y);
  if (params_.grid) return select_grid(blocked, max_new, out);
  const float threshold = std::max(static_cast<float>(params_.min_eigen_floor),
                                   static_cast<float>(params_.quality_level) * max_strength_);
  // The greedy choice visits candidates strongest first, so a first pass over only the
  // strongest ones gives the same corners whenever it fills all `max_new`; otherwise a second
  // pass over every candidate does. On texture most pixels pass the relative threshold.
  const float first = std::max(threshold, kFirstPassFraction * max_strength_);
  if (first > threshold) {
    collect_candidates(first);
    const int n = select_strongest(max_new, out);
    if (n == max_new) return n;
    grid_.clear();
    for (const cv::Point2f& p : blocked)
      grid_.add(p.x, p.y);
  }
  collect_candidates(threshold);
  return select_strongest(max_new, out);
}

int CornerDetector::select_strongest(int max_new, std::span<Corner> out) {
  std::make_heap(candidates_.begin(), candidates_.end(), stronger);
  int count = 0;
  auto end = candidates_.end();
  while (count < max_new && end != candidates_.begin()) {
    std::pop_heap(candidates_.begin(), end, stronger);
    --end;
    const Corner& c = *end;
    if (grid_.near(c.x_px, c.y_px)) continue;
    grid_.add(c.x_px, c.y_px);
    out[static_cast<std::size_t>(count++)] = c;
  }
  return count;
}

int CornerDetector::select_grid(std::span<const cv::Point2f> blocked, int max_new,
                                std::span<Corner> out) {
  collect_candidates(static_cast<float>(params_.min_eigen_floor));
  const int gc = params_.grid_cols;
  const int gr = params_.grid_rows;
  auto cell_of = [&](float x, float y) {
    const int cx = std::clamp(
        static_cast<int>(x * static_cast<float>(gc) / static_cast<float>(size_.width)), 0, gc - 1);
    const int cy = std::clamp(
        static_cast<int>(y * static_cast<float>(gr) / static_cast<float>(size_.height)), 0, gr - 1);
    return static_cast<std::size_t>(cy * gc + cx);
  };
  std::fill(cell_best_.begin(), cell_best_.end(), Corner{});
  std::fill(cell_blocked_.begin(), cell_blocked_.end(), 0);
  for (const cv::Point2f& p : blocked)
    cell_blocked_[cell_of(p.x, p.y)] = 1;
  // Candidates are visited strongest first, so each cell keeps the strongest corner that is not
  // too close to a blocked point or to a neighbouring cell's choice.
  std::make_heap(candidates_.begin(), candidates_.end(), stronger);
  auto end = candidates_.end();
  int filled = 0;
  const int cells = gc * gr;
  while (end != candidates_.begin() && filled < cells) {
    std::pop_heap(candidates_.begin(), end, stronger);
    --end;
    const Corner& c = *end;
    const std::size_t cell = cell_of(c.x_px, c.y_px);
    if (cell_blocked_[cell] || cell_best_[cell].strength > 0.0f) continue;
    if (grid_.near(c.x_px, c.y_px)) continue;
    grid_.add(c.x_px, c.y_px);
    cell_best_[cell] = c;
    ++filled;
  }
  // The chosen corners, strongest first: gather, then order (cells ≤ 10000, in place).
  int count = 0;
  for (const Corner& c : cell_best_) {
    if (c.strength > 0.0f) candidates_[static_cast<std::size_t>(count++)] = c;
  }
  const auto first = candidates_.begin();
  std::sort(first, first + count, [](const Corner& a, const Corner& b) { return stronger(b, a); });
  const int n = std::min(count, max_new);
  std::copy(first, first + n, out.begin());
  return n;
}

}  // namespace fbpf::core::vision
