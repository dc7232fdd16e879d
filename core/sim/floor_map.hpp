// The arena's floor as one grey raster (a top view), drawn once per arena from its procedural
// textures; the camera renderer samples it. The raster extends `margin_m` beyond the arena on
// every side with the base floor, since the camera sees past the arena's edge.
// Thread context: build() is reentrant; a built FloorMap is immutable and may be read by any
// number of threads.
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/common/expected.hpp"
#include "core/sim/arena.hpp"

namespace fbpf::core::sim {

struct FloorMapOptions {
  double resolution_m = 0.002;  // floor metres per raster pixel
  double margin_m = 1.5;
  int levels = 6;  // pyramid levels including the raster, [1, 10]
};

class FloorMap {
 public:
  // Draws every texture. Fails on a region with fewer than 3 points, a texture out of range
  // (mean outside [0, 255], contrast < 0, scale ≤ 0) or an image texture without an image.
  static Expected<FloorMap> build(const Arena& arena, const FloorMapOptions& options = {});

  // 8-bit grey, rows top (y = size + margin) to bottom (y = −margin), columns x = −margin → .
  [[nodiscard]] const cv::Mat& raster() const { return levels_.front(); }
  // The raster and its Gaussian pyramid (each level half the previous, cv::pyrDown): the
  // renderer samples the level whose texel matches a camera pixel's footprint, as a real lens
  // and sensor average the floor over that footprint (no aliasing of far, oblique texture).
  [[nodiscard]] const std::vector<cv::Mat>& levels() const { return levels_; }
  [[nodiscard]] double resolution_m() const { return resolution_m_; }
  [[nodiscard]] double margin_m() const { return margin_m_; }
  [[nodiscard]] const Vec2& size_m() const { return size_m_; }

  // Raster coordinates (column, row; continuous, pixel centres at integers) of a floor point.
  [[nodiscard]] Vec2 world_to_raster(const Vec2& p_m) const;
  [[nodiscard]] Vec2 raster_to_world(const Vec2& p_px) const;

 private:
  FloorMap(cv::Mat raster, double resolution_m, double margin_m, const Vec2& size_m);

  // Copies the levels into one block on transparent huge pages (Linux; elsewhere nothing).
  void move_to_huge_pages();

  std::vector<cv::Mat> levels_;
  std::shared_ptr<void> storage_;  // the levels' pixels when moved to huge pages
  double resolution_m_;
  double margin_m_;
  Vec2 size_m_;
};

// Draws one texture over a raster patch of `size` at `resolution_m` per pixel (a building block
// of FloorMap, public for tests): mean and standard deviation are the texture's.
[[nodiscard]] Expected<cv::Mat> draw_texture(const Texture& texture, cv::Size size,
                                             double resolution_m);

// Standard deviation (grey levels) of the texture's fine detail that a camera pixel of
// `pixel_m` footprint sees: the raster smoothed to that footprint, minus its 4× smoother
// version. Compared with the camera noise it says how "plain" a surface is physically.
[[nodiscard]] double detail_contrast(const cv::Mat& patch, double resolution_m, double pixel_m);

}  // namespace fbpf::core::sim
