#include "core/sim/camera_renderer.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/common/units.hpp"
#include "core/sim/quadrotor.hpp"
#include "tests/unit/sim/sim_fixtures.hpp"

namespace fbpf::core::sim {
namespace {

using testing::downward_mounting;

// Intensity-weighted centroid of the pixels brighter than `threshold` within `radius` of `near`.
Eigen::Vector2d bright_centroid(const cv::Mat& image, const Eigen::Vector2d& near, double radius,
                                int threshold, int background) {
  double sum = 0.0;
  Eigen::Vector2d acc = Eigen::Vector2d::Zero();
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      const int v = image.at<std::uint8_t>(r, c);
      if ((Eigen::Vector2d(c, r) - near).norm() > radius || v < threshold) continue;
      const double w = v - background;
      acc += w * Eigen::Vector2d(c, r);
      sum += w;
    }
  }
  return sum > 0.0 ? Eigen::Vector2d(acc / sum) : Eigen::Vector2d(-1.0, -1.0);
}

TEST(CameraRenderer, HorizontalFieldOfViewIs120Degrees) {
  const vision::CameraModel k = testing::shipped_fisheye();
  const cv::Point2d edge = k.project({std::tan(60.0 * kDegToRad), 0.0, 1.0});
  EXPECT_NEAR(edge.x, k.params().cx_px + 360.0, 0.1);
}

// A known floor point lands on the pixel the lens model predicts, for a tilted, yawed vehicle.
TEST(CameraRenderer, FloorPointLandsOnPredictedPixel) {
  const std::vector<Vec2> markers = {{2.10, 1.45}, {2.45, 1.10}, {1.55, 1.80}};
  const Arena arena = testing::marker_arena(markers, 0.012);
  auto floor = FloorMap::build(arena, {.margin_m = 0.6});
  ASSERT_TRUE(floor) << floor.error().message;
  const vision::CameraModel k = testing::shipped_fisheye();
  auto renderer = CameraRenderer::create(
      k, {.noise_sigma = 0.0, .vignetting = 0.0, .field = vision::Field::kProgressive}, 1);
  ASSERT_TRUE(renderer) << renderer.error().message;

  const Eigen::Vector3d position(2.0, 1.5, 0.45);
  const Mat3 r_world_body =
      rotation_from_euler(4.0 * kDegToRad, -3.0 * kDegToRad, 30.0 * kDegToRad);
  const CameraPose pose = camera_pose(position, r_world_body, downward_mounting());
  cv::Mat image;
  renderer->render(*floor, pose, pose, image);
  ASSERT_EQ(image.cols, 720);
  ASSERT_EQ(image.rows, 480);
  for (const Vec2& m : markers) {
    const Eigen::Vector3d p_camera =
        pose.R_world_camera.transpose() * (Eigen::Vector3d(m.x(), m.y(), 0.0) - position);
    const cv::Point2d projected = k.project({p_camera.x(), p_camera.y(), p_camera.z()});
    const Eigen::Vector2d predicted(projected.x, projected.y);
    ASSERT_GT(predicted.x(), 20.0);
    ASSERT_LT(predicted.x(), 700.0);
    ASSERT_GT(predicted.y(), 20.0);
    ASSERT_LT(predicted.y(), 460.0);
    const Eigen::Vector2d seen = bright_centroid(image, predicted, 20.0, 60, 40);
    EXPECT_NEAR(seen.x(), predicted.x(), 0.35) << "marker " << m.transpose();
    EXPECT_NEAR(seen.y(), predicted.y(), 0.35) << "marker " << m.transpose();
  }
}

// The mounting: the top of the image looks towards the nose, the right towards the right wing.
TEST(CameraRenderer, ImageAxesFollowTheMounting) {
  const Arena arena = testing::marker_arena({{2.2, 1.5}, {2.0, 1.3}}, 0.02);
  auto floor = FloorMap::build(arena, {.margin_m = 0.6});
  ASSERT_TRUE(floor);
  auto renderer = CameraRenderer::create(testing::shipped_fisheye(),
                                         {.noise_sigma = 0.0, .vignetting = 0.0}, 1);
  ASSERT_TRUE(renderer);
  const CameraPose pose =
      camera_pose({2.0, 1.5, 0.4}, Mat3::Identity(), downward_mounting());  // nose along +x
  cv::Mat image;
  renderer->render(*floor, pose, pose, image);
  // (2.2, 1.5) is ahead: above the centre. (2.0, 1.3) is to the right (−y): right of centre.
  const Eigen::Vector2d ahead = bright_centroid(image, {359.5, 120.0}, 120.0, 100, 40);
  const Eigen::Vector2d right = bright_centroid(image, {500.0, 239.5}, 120.0, 100, 40);
  EXPECT_NEAR(ahead.x(), 359.5, 0.5);
  EXPECT_LT(ahead.y(), 200.0);
  EXPECT_GT(right.x(), 400.0);
  EXPECT_NEAR(right.y(), 239.5, 0.5);
}

TEST(CameraRenderer, NoiseHasItsSigmaAndChangesEveryFrame) {
  auto scene = testing::noise_scene(2.5, 3);
  ASSERT_TRUE(scene.floor);
  ASSERT_TRUE(scene.renderer);
  cv::Mat a;
  cv::Mat b;
  scene.render(a);
  a = a.clone();
  scene.render(b);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(a, mean, stddev);
  EXPECT_NEAR(mean[0], 100.0, 0.1);
  EXPECT_NEAR(stddev[0], 2.5, 0.1);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  EXPECT_GT(cv::mean(diff)[0], 1.5);  // independent draws differ by ≈ 2.5·2/√π
}

TEST(CameraRenderer, InterlacedOddRowsComeFromTheSecondPose) {
  const Arena arena = testing::marker_arena({{2.0, 1.5}}, 0.03);
  auto floor = FloorMap::build(arena, {.margin_m = 0.6});
  ASSERT_TRUE(floor);
  auto renderer = CameraRenderer::create(
      testing::shipped_fisheye(),
      {.noise_sigma = 0.0, .vignetting = 0.0, .field = vision::Field::kInterlaced}, 1);
  ASSERT_TRUE(renderer);
  const CameraPose even = camera_pose({2.0, 1.5, 0.45}, Mat3::Identity(), downward_mounting());
  const CameraPose odd = camera_pose({2.0, 1.55, 0.45}, Mat3::Identity(), downward_mounting());
  cv::Mat image;
  renderer->render(*floor, even, odd, image);
  // Moving +y (left) shifts the marker to the right in the odd rows only.
  EXPECT_GT(image.at<std::uint8_t>(240, 360), 200);
  EXPECT_LT(image.at<std::uint8_t>(241, 360), 100);
}

// Renderers built on one shared geometry render what renderers with their own geometry render;
// another lens or exposure gives other tables, and a renderer refuses a geometry built for
// another exposure.
TEST(CameraRenderer, SharedGeometryFollowsLensAndExposure) {
  const Arena arena = testing::marker_arena({{2.0, 1.5}, {2.3, 1.2}}, 0.05);
  auto floor = FloorMap::build(arena, {.margin_m = 0.6});
  ASSERT_TRUE(floor);
  const CameraPose pose = camera_pose({2.1, 1.4, 0.45}, Mat3::Identity(), downward_mounting());
  const auto image_of = [&](CameraRenderer& renderer) {
    cv::Mat image;
    renderer.render(*floor, pose, pose, image);
    return image;
  };
  const auto render = [&](const vision::CameraModel& k, double vignetting, double gain) {
    auto renderer =
        CameraRenderer::create(k, {.noise_sigma = 0.0, .gain = gain, .vignetting = vignetting}, 1);
    return image_of(*renderer);
  };
  const auto differ = [](const cv::Mat& a, const cv::Mat& b) {
    return cv::norm(a, b, cv::NORM_INF);
  };
  vision::CameraParams other_lens = testing::shipped_fisheye_params();
  other_lens.fx_px *= 1.1;
  const PhotometricOptions photometric{.noise_sigma = 0.0};
  auto shared = RenderGeometry::create(testing::shipped_fisheye(), photometric);
  ASSERT_TRUE(shared);
  auto first = CameraRenderer::create(*shared, photometric, 1);
  auto second = CameraRenderer::create(*shared, photometric, 2);
  ASSERT_TRUE(first && second);
  const cv::Mat base = render(testing::shipped_fisheye(), 0.25, 1.0);
  EXPECT_EQ(differ(base, image_of(*first)), 0.0);
  EXPECT_EQ(differ(base, image_of(*second)), 0.0);
  EXPECT_GT(differ(base, render(testing::camera_of(other_lens), 0.25, 1.0)), 100.0);
  EXPECT_GT(differ(base, render(testing::shipped_fisheye(), 0.0, 1.0)), 5.0);
  EXPECT_GT(differ(base, render(testing::shipped_fisheye(), 0.25, 0.8)), 5.0);
  EXPECT_FALSE(CameraRenderer::create(*shared, {.noise_sigma = 0.0, .gain = 0.8}, 1));
  EXPECT_FALSE(CameraRenderer::create(*shared, {.noise_sigma = 0.0, .vignetting = 0.1}, 1));
  EXPECT_FALSE(CameraRenderer::create(std::shared_ptr<const RenderGeometry>(), photometric, 1));
}

// The AVX2 rows are the portable rows bit for bit: over texture, the horizon (a tilted camera)
// and the raster's edge, progressive and interlaced, at a width that is no whole number of spans.
TEST(CameraRenderer, SamePixelsWithAndWithoutAvx2) {
  Arena arena;
  arena.size_m = {2.0, 1.5};
  arena.floor = {.kind = TextureKind::kGravel, .mean = 120.0, .contrast = 30.0, .scale_m = 0.01};
  auto floor = FloorMap::build(arena, {.margin_m = 0.3});
  ASSERT_TRUE(floor);
  vision::CameraParams odd_width = testing::shipped_fisheye_params();
  odd_width.width_px = 701;
  odd_width.cx_px = 350.0;
  for (const vision::CameraModel& k : {testing::shipped_fisheye(), testing::camera_of(odd_width)}) {
    for (const bool interlaced : {false, true}) {
      const PhotometricOptions photometric{
          .noise_sigma = 0.0,
          .field = interlaced ? vision::Field::kInterlaced : vision::Field::kProgressive};
      auto fast = CameraRenderer::create(k, photometric, 1);
      auto portable = CameraRenderer::create(k, photometric, 1);
      ASSERT_TRUE(fast && portable);
      if (!fast->uses_avx2()) GTEST_SKIP() << "this CPU has no AVX2";
      portable->disable_avx2();
      for (const double tilt_deg : {0.0, 25.0, 70.0}) {
        const Mat3 attitude =
            rotation_from_euler(tilt_deg * kDegToRad, 0.3 * tilt_deg * kDegToRad, 0.4);
        const CameraPose pose = camera_pose({1.7, 1.1, 0.5}, attitude, downward_mounting());
        const CameraPose odd = camera_pose({1.72, 1.1, 0.5}, attitude, downward_mounting());
        cv::Mat a;
        cv::Mat b;
        fast->render(*floor, pose, odd, a);
        portable->render(*floor, pose, odd, b);
        EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << k.width_px() << ' ' << tilt_deg;
        EXPECT_GT(cv::countNonZero(a), a.total() / 4);
      }
    }
  }
}

TEST(CameraRenderer, RejectsBadOptions) {
  EXPECT_FALSE(CameraRenderer::create(testing::shipped_fisheye(), {.noise_sigma = -1.0}, 1));
  EXPECT_FALSE(CameraRenderer::create(testing::shipped_fisheye(), {.vignetting = 1.0}, 1));
  EXPECT_FALSE(CameraRenderer::create(testing::shipped_fisheye(), {.gain = 0.0}, 1));
  EXPECT_FALSE(CameraRenderer::create(testing::shipped_fisheye(), {.blur_sigma_px = 11.0}, 1));
  vision::CameraParams huge = testing::shipped_fisheye_params();
  huge.width_px = 5000;
  huge.cx_px = 2500.0;
  EXPECT_FALSE(RenderGeometry::create(testing::camera_of(huge), {}));
}

}  // namespace
}  // namespace fbpf::core::sim
