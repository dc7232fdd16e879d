// Shi-Tomasi corners: the min-eigenvalue map of the 3x3-summed Sobel gradient matrix (the
// units of cv::cornerMinEigenVal with blockSize 3, ksize 3 on 8-bit images), local maxima,
// then either the N strongest above max(quality·best, floor) at least min_distance apart, or
// the strongest of each grid cell above the floor. Existing tracks can block their
// neighbourhood (and, for the grid, their cell) so that a top-up only fills gaps.
// All buffers are sized by allocate(); select() and compute_strength() allocate nothing.
// Thread context: thread-bound.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace fbpf::core::vision {

struct CornerParams {
  double quality_level = 0.01;
  double min_eigen_floor = 0.002;
  double min_distance_px = 10.0;
  bool grid = false;
  int grid_cols = 10;
  int grid_rows = 10;
  int border_px = 4;  // no corner closer than this to an edge
};

struct Corner {
  float strength = 0.0f;
  float x_px = 0.0f;
  float y_px = 0.0f;
};

class CornerDetector {
 public:
  // `max_blocked`: the most points select() may be given to avoid; `max_corners`: per call.
  void allocate(cv::Size size, const CornerParams& params, int max_blocked, int max_corners);

  // The min-eigenvalue map of `image` (CV_8UC1 of the allocated size whose memory is valid
  // 16 px beyond every edge, as an ImagePyramid level with the tracker's border is).
  void compute_strength(const cv::Mat& image);
  [[nodiscard]] const cv::Mat& strength() const { return strength_; }
  // The largest strength inside the detection border, from the last compute_strength().
  [[nodiscard]] float max_strength() const { return max_strength_; }
  // Whether compute_strength() runs its AVX2 version (where the CPU has AVX2; the same map bit
  // for bit); tests and benchmarks turn it off to compare.
  [[nodiscard]] bool uses_avx2() const { return use_avx2_; }
  void disable_avx2() { use_avx2_ = false; }

  // Appends up to `max_new` corners, strongest first, to `out` (which must have room) and
  // returns how many. None lies within min_distance of `blocked` or of another.
  int select(std::span<const cv::Point2f> blocked, int max_new, std::span<Corner> out);

 private:
  struct SpatialGrid {
    void allocate(cv::Size size, double min_distance_px, int capacity);
    void clear();
    [[nodiscard]] bool near(float x, float y) const;
    void add(float x, float y);
    double min_distance_sq = 0.0;
    double cell_px = 1.0;
    int cols = 0;
    int rows = 0;
    int reach = 0;
    std::vector<int> head;
    std::vector<int> next;
    std::vector<cv::Point2f> points;
  };

  void collect_candidates(float threshold);
  int select_strongest(int max_new, std::span<Corner> out);
  int select_grid(std::span<const cv::Point2f> blocked, int max_new, std::span<Corner> out);

  CornerParams params_;
  cv::Size size_;
  int padded_width_ = 0;
  cv::Mat strength_storage_;        // CV_32F, rows padded to whole vectors
  cv::Mat strength_;                // the image-sized view of it
  std::vector<std::int32_t> ring_;  // 3 rows × 3 products (xx, xy, yy) of Sobel gradients
  std::vector<std::int32_t> vsum_;  // vertical 3-sums of the products, one row
  std::vector<Corner> candidates_;
  std::vector<Corner> cell_best_;
  std::vector<std::uint8_t> cell_blocked_;
  SpatialGrid grid_;
  float max_strength_ = 0.0f;
  bool use_avx2_ = false;  // compute_strength()'s AVX2 version (the same map), where the CPU has it
};

}  // namespace fbpf::core::vision
