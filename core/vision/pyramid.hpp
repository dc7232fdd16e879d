// An image pyramid with replicated borders, sized once and rebuilt in place for every frame
// (no allocation after allocate()). Level 0 is a copy of the input: the caller's frame buffer
// may be reused as soon as build() returns. Level i+1 is OpenCV's pyrDown of level i (5x5
// Gaussian, sizes rounded up), so coordinates scale by exactly 1/2 per level.
// Thread context: thread-bound (the owning tracker's thread).
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

namespace fbpf::core::vision {

class ImagePyramid {
 public:
  // `levels` above the base; at least `border_px` (and at least 48) replicated pixels around
  // every level.
  void allocate(cv::Size base, int levels, int border_px);
  // `image`: CV_8UC1 of the base size, any step (a field is a view with twice the row step).
  void build(const cv::Mat& image);

  [[nodiscard]] int levels() const { return static_cast<int>(levels_.size()) - 1; }
  [[nodiscard]] int border_px() const { return border_px_; }
  // The interior of level `i` (a view into the padded storage: reads up to border_px() beyond
  // every edge are valid).
  [[nodiscard]] const cv::Mat& level(int i) const { return levels_[static_cast<std::size_t>(i)]; }

 private:
  void fill_border(int i);
  std::vector<cv::Mat> padded_;
  std::vector<cv::Mat> levels_;
  std::vector<std::uint16_t> row_;  // pyrDown's vertical sums, one padded row
  int border_px_ = 0;
};

}  // namespace fbpf::core::vision
