#include "core/vision/pyramid.hpp"

#include <algorithm>
#include <cstring>

#include <opencv2/core/hal/intrin.hpp>

namespace fbpf::core::vision {

namespace {
// The vector loops read up to 42 px past a level's right edge.
constexpr int kMinBorderPx = 48;
}  // namespace

void ImagePyramid::allocate(cv::Size base, int levels, int border_px) {
  border_px = std::max(border_px, kMinBorderPx);
  border_px_ = border_px;
  padded_.clear();
  levels_.clear();
  cv::Size size = base;
  for (int i = 0; i <= levels; ++i) {
    cv::Mat padded(size.height + 2 * border_px, size.width + 2 * border_px, CV_8UC1, cv::Scalar(0));
    levels_.push_back(padded(cv::Rect(border_px, border_px, size.width, size.height)));
    padded_.push_back(std::move(padded));
    size = cv::Size((size.width + 1) / 2, (size.height + 1) / 2);
  }
  row_.assign(static_cast<std::size_t>(base.width + 2 * border_px + 64), 0);
}

void ImagePyramid::fill_border(int i) {
  cv::Mat& padded = padded_[static_cast<std::size_t>(i)];
  const cv::Mat& interior = levels_[static_cast<std::size_t>(i)];
  const int b = border_px_;
  const int w = interior.cols;
  for (int y = 0; y < interior.rows; ++y) {
    std::uint8_t* row = padded.ptr<std::uint8_t>(y + b);
    std::memset(row, row[b], static_cast<std::size_t>(b));
    std::memset(row + b + w, row[b + w - 1], static_cast<std::size_t>(b));
  }
  const std::size_t row_bytes = static_cast<std::size_t>(padded.cols);
  for (int y = 0; y < b; ++y) {
    std::memcpy(padded.ptr<std::uint8_t>(y), padded.ptr<std::uint8_t>(b), row_bytes);
    std::memcpy(padded.ptr<std::uint8_t>(b + interior.rows + y),
                padded.ptr<std::uint8_t>(b + interior.rows - 1), row_bytes);
  }
}

void ImagePyramid::build(const cv::Mat& image) {
  cv::Mat& base = levels_[0];
  for (int y = 0; y < base.rows; ++y) {
    std::memcpy(base.ptr<std::uint8_t>(y), image.ptr<std::uint8_t>(y),
                static_cast<std::size_t>(base.cols));
  }
  fill_border(0);
  std::uint16_t* sums = row_.data();
  const cv::v_uint16x8 round = cv::v_setall_u16(128);
  for (std::size_t i = 1; i < levels_.size(); ++i) {
    const cv::Mat& src = levels_[i - 1];
    cv::Mat& dst = levels_[i];
    // Source columns -2 .. 2·w_dst + 1 are read (in whole vectors: a few more, inside the
    // border); outputs past the edge land in the border, which fill_border() rewrites.
    const int x0 = -2;
    const int x1 = 2 * dst.cols + 2;
    for (int y = 0; y < dst.rows; ++y) {
      const std::uint8_t* r0 = src.ptr<std::uint8_t>(2 * y - 2);
      const std::uint8_t* r1 = src.ptr<std::uint8_t>(2 * y - 1);
      const std::uint8_t* r2 = src.ptr<std::uint8_t>(2 * y);
      const std::uint8_t* r3 = src.ptr<std::uint8_t>(2 * y + 1);
      const std::uint8_t* r4 = src.ptr<std::uint8_t>(2 * y + 2);
      for (int x = x0; x < x1 + 32; x += 8) {
        const cv::v_uint16x8 a = cv::v_load_expand(r0 + x) + cv::v_load_expand(r4 + x);
        const cv::v_uint16x8 b = cv::v_load_expand(r1 + x) + cv::v_load_expand(r3 + x);
        const cv::v_uint16x8 c = cv::v_load_expand(r2 + x);
        cv::v_store(sums + (x - x0), a + (b << 2) + (c << 2) + (c << 1));
      }
      std::uint8_t* out = dst.ptr<std::uint8_t>(y);
      const std::uint16_t* s = sums - x0;  // s[x] is the sum of source column x
      for (int x = 0; x < dst.cols; x += 8) {
        cv::v_uint16x8 em, om, e0, o0, ep, op;
        cv::v_load_deinterleave(s + 2 * x - 2, em, om);
        cv::v_load_deinterleave(s + 2 * x, e0, o0);
        cv::v_load_deinterleave(s + 2 * x + 2, ep, op);
        const cv::v_uint16x8 v = em + ep + ((om + o0) << 2) + (e0 << 2) + (e0 << 1) + round;
        cv::v_pack_store(out + x, v >> 8);
      }
    }
    fill_border(static_cast<int>(i));
  }
}

}  // namespace fbpf::core::vision
