// Pyramidal Lucas-Kanade (Bouguet's iterative scheme, as cv::calcOpticalFlowPyrLK) between two
// ImagePyramids, allocation-free. The template's gradients are the Scharr derivatives of its
// own interpolated patch, so a pyramid needs no gradient images; fixed-point bilinear sampling
// with SIMD (OpenCV's universal intrinsics). Thread context: thread-bound.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core/types.hpp>

#include "core/vision/pyramid.hpp"

namespace fbpf::core::vision {

struct LkParams {
  int window_width_px = 21;   // odd
  int window_height_px = 21;  // odd
  int max_level = 3;
  int max_iterations = 30;
  double epsilon_px = 0.01;
  double min_eigen = 1e-4;  // cv::calcOpticalFlowPyrLK's minEigThreshold
};

// The 8-bit bilinear weights (w00, w01, w10, w11) of the texel offsets a (x) and b (y) in
// [0, 1]: each ≥ 0 and their sum exactly 256, so that a weighted sum of 8-bit texels fits 16 bits.
[[nodiscard]] std::array<std::uint16_t, 4> bilinear_weights_q8(float a, float b);

class LucasKanade {
 public:
  void allocate(const LkParams& params);
  // Whether the window loops run their AVX2 version (where the CPU has AVX2; the same results
  // bit for bit); tests and benchmarks turn it off to compare.
  [[nodiscard]] bool uses_avx2() const { return use_avx2_; }
  void disable_avx2() { use_avx2_ = false; }
  // The border an ImagePyramid needs for this window.
  [[nodiscard]] static int border_px(const LkParams& params);

  // Tracks `from` (level-0 pixels of `a`) into `b`. `to` holds the initial guesses on entry
  // and the results on return; `ok[i]` is 1 when point i converged inside the image with a
  // well-conditioned window. All spans have the same length. `max_level` below the configured
  // one limits the pyramid levels used (for a check that starts from a good guess).
  void track(const ImagePyramid& a, const ImagePyramid& b, std::span<const cv::Point2f> from,
             std::span<cv::Point2f> to, std::span<std::uint8_t> ok, int max_level = -1);

 private:
  bool track_point(const ImagePyramid& a, const ImagePyramid& b, cv::Point2f from, cv::Point2f& to,
                   int max_level);
  bool make_template(const cv::Mat& image, cv::Point2f p, float g[3]);

  LkParams params_;
  int padded_width_ = 0;             // window width rounded up to 8
  int patch_width_ = 0;              // padded_width_ + 8
  std::vector<std::int16_t> patch_;  // (h + 2) × patch_width_, intensities × 32
  std::vector<std::int16_t> ti_;     // h × padded_width_, template intensities × 32
  std::vector<std::int16_t> tx_;     // template x gradients (Scharr units: 32 × DN/px)
  std::vector<std::int16_t> ty_;
  std::vector<std::int16_t> row_;  // one sampled row of the moving window
  bool use_avx2_ =
      false;  // the window loops' AVX2 version (the same results), where the CPU has it
};

}  // namespace fbpf::core::vision
