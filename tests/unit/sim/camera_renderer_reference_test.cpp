// The fast renderer (precomputed rays, one homography per frame, exact mapping at span nodes,
// blocked traversal, fixed-point bilinear sampling) against a slow reference written from the
// renderer's definition: per pixel the lens inverted, the ray intersected with the floor in
// double precision, the pyramid level of that pixel's own footprint, bilinear sampling in
// double. Noise off, so the comparison sees geometry, level choice and sampling only.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/common/units.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/floor_map.hpp"
#include "core/sim/quadrotor.hpp"
#include "tests/unit/sim/sim_fixtures.hpp"

namespace fbpf::core::sim {
namespace {

using testing::downward_mounting;

// Gravel, carpet and wood beside a plain base: texture at every scale under the camera.
Arena textured_arena() {
  Arena arena;
  arena.size_m = {3.0, 2.5};
  arena.floor = {.kind = TextureKind::kPlain, .mean = 110.0, .contrast = 6.0, .scale_m = 0.03};
  arena.regions.push_back(
      {.name = "gravel",
       .polygon_m = {{0.8, 0.6}, {1.7, 0.6}, {1.7, 1.6}, {0.8, 1.6}},
       .texture = {
           .kind = TextureKind::kGravel, .mean = 120.0, .contrast = 40.0, .scale_m = 0.012}});
  arena.regions.push_back(
      {.name = "carpet",
       .polygon_m = {{1.7, 0.9}, {2.6, 1.0}, {2.5, 2.2}, {1.6, 2.0}},
       .texture = {.kind = TextureKind::kCarpet, .mean = 90.0, .contrast = 30.0, .scale_m = 0.02}});
  arena.regions.push_back(
      {.name = "wood",
       .polygon_m = {{0.3, 1.6}, {1.6, 1.6}, {1.6, 2.3}, {0.3, 2.3}},
       .texture = {.kind = TextureKind::kWood, .mean = 150.0, .contrast = 25.0, .scale_m = 0.1}});
  return arena;
}

double bilinear(const cv::Mat& level, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0;
  const double fy = y - y0;
  const auto at = [&](int r, int c) { return static_cast<double>(level.at<std::uint8_t>(r, c)); };
  return (1.0 - fy) * ((1.0 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
         fy * ((1.0 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

// The renderer's definition, pixel by pixel. `rays` holds every pixel's undistorted ray (NaN
// where the lens cannot be inverted), shared by the poses; a negative value marks a pixel that
// sees no floor.
class Reference {
 public:
  Reference(const vision::CameraModel& camera, const PhotometricOptions& photometric)
      : k_(camera.params()), photometric_(photometric) {
    rays_.resize(static_cast<std::size_t>(k_.width_px * k_.height_px));
    footprint_.resize(rays_.size());
    // The normalized ray of a pixel: the camera model's unit ray over its z.
    const auto unproject = [&camera](double u, double v, Eigen::Vector2d& ray) {
      const cv::Point3d d = camera.unproject({u, v});
      ray = {d.x / d.z, d.y / d.z};
      return d.z > 0.0 && std::isfinite(ray.x()) && std::isfinite(ray.y());
    };
    for (int r = 0; r < k_.height_px; ++r) {
      for (int c = 0; c < k_.width_px; ++c) {
        const std::size_t i = index(r, c);
        Eigen::Vector2d ray;
        Eigen::Vector2d right;
        Eigen::Vector2d down;
        if (!unproject(c, r, ray)) {
          rays_[i] = {NAN, NAN};
          continue;
        }
        rays_[i] = ray;
        footprint_[i] = unproject(c + 1.0, r, right) && unproject(c, r + 1.0, down)
                            ? std::max((right - ray).norm(), (down - ray).norm())
                            : 1e3;
      }
    }
  }

  cv::Mat render(const FloorMap& floor, const CameraPose& pose) const {
    cv::Mat out(k_.height_px, k_.width_px, CV_64F, cv::Scalar(-1.0));
    const std::vector<cv::Mat>& levels = floor.levels();
    const double corner2 = std::pow(std::max(k_.cx_px, k_.width_px - 1 - k_.cx_px), 2) +
                           std::pow(std::max(k_.cy_px, k_.height_px - 1 - k_.cy_px), 2);
    const double height = pose.position_m.z();
    for (int r = 0; r < k_.height_px; ++r) {
      for (int c = 0; c < k_.width_px; ++c) {
        const Eigen::Vector2d& n = rays_[index(r, c)];
        if (!std::isfinite(n.x())) continue;
        const Eigen::Vector3d d = pose.R_world_camera * Eigen::Vector3d(n.x(), n.y(), 1.0);
        if (!(d.z() < 0.0)) continue;
        const Eigen::Vector3d p = pose.position_m + d * (-height / d.z());
        const Vec2 raster = floor.world_to_raster(p.head<2>());
        // The level whose texel matches the footprint of a level camera at this height.
        const double texels = footprint_[index(r, c)] * height / floor.resolution_m();
        const int l = std::clamp(static_cast<int>(std::floor(std::log2(texels))), 0,
                                 static_cast<int>(levels.size()) - 1);
        const cv::Mat& level = levels[static_cast<std::size_t>(l)];
        const double s = 1.0 / static_cast<double>(1 << l);
        const double x = (raster.x() + 0.5) * s - 0.5;
        const double y = (raster.y() + 0.5) * s - 0.5;
        if (!(x >= 0.0 && y >= 0.0 && x < level.cols - 1 && y < level.rows - 1)) continue;
        const double rho2 = (std::pow(c - k_.cx_px, 2) + std::pow(r - k_.cy_px, 2)) / corner2;
        const double gain = photometric_.gain * (1.0 - photometric_.vignetting * rho2);
        out.at<double>(r, c) = std::min(bilinear(level, x, y) * gain, 255.0);
      }
    }
    return out;
  }

 private:
  std::size_t index(int r, int c) const {
    return static_cast<std::size_t>(r) * static_cast<std::size_t>(k_.width_px) +
           static_cast<std::size_t>(c);
  }

  vision::CameraParams k_;
  PhotometricOptions photometric_;
  std::vector<Eigen::Vector2d> rays_;
  std::vector<double> footprint_;
};

struct Comparison {
  double mean_abs_diff = 0.0;   // over pixels both render
  double mismatch_share = 0.0;  // pixels one renders black and the other does not
  int compared = 0;
};

// `shift_px` moves the fast image's pixels right before comparing (a control: a renderer one
// pixel off must fail the bound the real one meets).
Comparison compare(const cv::Mat& fast, const cv::Mat& reference, int shift_px = 0) {
  Comparison out;
  double sum = 0.0;
  int mismatched = 0;
  int total = 0;
  for (int r = 0; r < fast.rows; ++r) {
    for (int c = 0; c + shift_px < fast.cols; ++c) {
      const int f = fast.at<std::uint8_t>(r, c + shift_px);
      const double ref = reference.at<double>(r, c);
      ++total;
      if (ref < 0.0 || f == 0) {
        mismatched += (ref < 0.0) != (f == 0) ? 1 : 0;
        continue;
      }
      sum += std::abs(f - ref);
      ++out.compared;
    }
  }
  out.mean_abs_diff = out.compared > 0 ? sum / out.compared : 1e9;
  out.mismatch_share = static_cast<double>(mismatched) / total;
  return out;
}

TEST(CameraRendererReference, MatchesTheSlowPathOnSeveralPoses) {
  auto floor = FloorMap::build(textured_arena(), {.margin_m = 0.6});
  ASSERT_TRUE(floor) << floor.error().message;
  const vision::CameraModel k = testing::shipped_fisheye();
  const PhotometricOptions photometric{.noise_sigma = 0.0, .vignetting = 0.25};
  auto renderer = CameraRenderer::create(k, photometric, 1);
  ASSERT_TRUE(renderer) << renderer.error().message;
  const Reference reference(k, photometric);

  struct Case {
    Eigen::Vector3d position_m;
    double roll_deg, pitch_deg, yaw_deg;
  };
  const std::vector<Case> cases = {
      {{1.30, 1.20, 0.45}, 0.0, 0.0, 0.0},     // the flight height, level
      {{1.70, 1.40, 0.45}, 6.0, -4.0, 37.0},   // tilted and yawed over the region seams
      {{1.50, 1.50, 1.10}, -3.0, 8.0, -120.0}  // high: coarse pyramid levels, the raster's edge
  };
  cv::Mat image;
  for (const Case& c : cases) {
    const CameraPose pose = camera_pose(
        c.position_m,
        rotation_from_euler(c.roll_deg * kDegToRad, c.pitch_deg * kDegToRad, c.yaw_deg * kDegToRad),
        downward_mounting());
    renderer->render(*floor, pose, pose, image);
    const cv::Mat slow = reference.render(*floor, pose);
    const Comparison same = compare(image, slow);
    const Comparison shifted = compare(image, slow, 1);
    SCOPED_TRACE(::testing::Message() << "pose " << c.position_m.transpose() << " rpy "
                                      << c.roll_deg << " " << c.pitch_deg << " " << c.yaw_deg);
    EXPECT_GT(same.compared, static_cast<int>(image.total() / 2));
    EXPECT_LT(same.mean_abs_diff, 1.0);
    EXPECT_LT(same.mismatch_share, 0.01);
    // The control: one pixel off is far outside the bound.
    EXPECT_GT(shifted.mean_abs_diff, 3.0);
  }
}

// The photometric noise is re-drawn every frame: at a fixed pixel it varies over frames with
// its sigma, and consecutive frames' noise is uncorrelated (a frozen or slowly sliding pattern
// would be correlated and would give the tracker corners to lock on to on a plain floor).
TEST(CameraRendererReference, NoiseIsRedrawnEveryFrame) {
  auto scene = testing::noise_scene(2.5, 11);
  ASSERT_TRUE(scene.floor);
  ASSERT_TRUE(scene.renderer);
  constexpr int kFrames = 24;
  const cv::Rect patch(300, 200, 120, 80);
  std::vector<cv::Mat> noise;
  cv::Mat image;
  for (int f = 0; f < kFrames; ++f) {
    scene.render(image);
    cv::Mat n;
    image(patch).convertTo(n, CV_64F, 1.0, -100.0);
    noise.push_back(n);
  }
  // Temporal sigma per pixel, averaged over the patch.
  double variance = 0.0;
  for (int r = 0; r < patch.height; ++r) {
    for (int c = 0; c < patch.width; ++c) {
      double s = 0.0;
      double s2 = 0.0;
      for (const cv::Mat& n : noise) {
        s += n.at<double>(r, c);
        s2 += n.at<double>(r, c) * n.at<double>(r, c);
      }
      variance += s2 / kFrames - (s / kFrames) * (s / kFrames);
    }
  }
  variance /= patch.area();
  EXPECT_NEAR(std::sqrt(variance * kFrames / (kFrames - 1)), 2.5, 0.1);
  // Correlation of consecutive frames at the same pixel, and at a one-pixel offset.
  for (int shift : {0, 1}) {
    double sum = 0.0;
    double norm = 0.0;
    for (int f = 1; f < kFrames; ++f) {
      const cv::Mat a =
          noise[static_cast<std::size_t>(f - 1)](cv::Rect(0, 0, patch.width - shift, patch.height));
      const cv::Mat b =
          noise[static_cast<std::size_t>(f)](cv::Rect(shift, 0, patch.width - shift, patch.height));
      sum += a.dot(b);
      norm += std::sqrt(a.dot(a) * b.dot(b));
    }
    EXPECT_LT(std::abs(sum / norm), 0.03) << "shift " << shift;
  }
}

}  // namespace
}  // namespace fbpf::core::sim
