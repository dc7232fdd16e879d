#include "core/sim/floor_map.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tests/unit/sim/sim_fixtures.hpp"

namespace fbpf::core::sim {
namespace {

TEST(FloorMap, WorldAndRasterCoordinatesAreInverse) {
  Arena arena;
  auto map = FloorMap::build(arena, {.resolution_m = 0.01, .margin_m = 0.5, .levels = 2});
  ASSERT_TRUE(map) << map.error().message;
  const Vec2 p(1.234, 2.5);
  const Vec2 back = map->raster_to_world(map->world_to_raster(p));
  EXPECT_NEAR(back.x(), p.x(), 1e-12);
  EXPECT_NEAR(back.y(), p.y(), 1e-12);
  // The arena's corner (0, 0) is `margin` in from the raster's bottom-left corner.
  const Vec2 corner = map->world_to_raster({0.0, 0.0});
  EXPECT_NEAR(corner.x(), 0.5 / 0.01 - 0.5, 1e-9);
  EXPECT_NEAR(corner.y(), (3.0 + 0.5) / 0.01 - 0.5, 1e-9);
  EXPECT_EQ(map->raster().cols, 500);
  EXPECT_EQ(map->raster().rows, 400);
  ASSERT_EQ(map->levels().size(), 2U);
  EXPECT_EQ(map->levels()[1].cols, 250);
}

TEST(FloorMap, EveryTextureHasItsMeanAndContrast) {
  for (TextureKind kind :
       {TextureKind::kPlain, TextureKind::kGravel, TextureKind::kCarpet, TextureKind::kNoise,
        TextureKind::kTiles, TextureKind::kSpeckle, TextureKind::kWood}) {
    const Texture t{.kind = kind, .mean = 120.0, .contrast = 20.0, .scale_m = 0.02, .seed = 7};
    auto patch = draw_texture(t, cv::Size(400, 300), 0.002);
    ASSERT_TRUE(patch) << texture_kind_name(kind);
    cv::Scalar mean;
    cv::Scalar stddev;
    cv::meanStdDev(*patch, mean, stddev);
    EXPECT_NEAR(mean[0], 120.0, 1.5) << texture_kind_name(kind);
    EXPECT_NEAR(stddev[0], 20.0, 1.5) << texture_kind_name(kind);
    // Same seed, same pattern.
    auto again = draw_texture(t, cv::Size(400, 300), 0.002);
    EXPECT_EQ(cv::norm(*patch, *again, cv::NORM_INF), 0.0) << texture_kind_name(kind);
  }
}

TEST(FloorMap, PlainFloorHasLittleDetailAgainstCameraNoiseTexturesMuch) {
  const Texture plain{.kind = TextureKind::kPlain, .mean = 128.0, .contrast = 1.5, .scale_m = 0.05};
  const Texture gravel{
      .kind = TextureKind::kGravel, .mean = 128.0, .contrast = 40.0, .scale_m = 0.012};
  auto a = draw_texture(plain, cv::Size(500, 500), 0.002);
  auto b = draw_texture(gravel, cv::Size(500, 500), 0.002);
  ASSERT_TRUE(a && b);
  const double camera_pixel_m = 0.0013;
  EXPECT_LT(detail_contrast(*a, 0.002, camera_pixel_m), 0.5);
  EXPECT_GT(detail_contrast(*b, 0.002, camera_pixel_m), 10.0);
}

TEST(FloorMap, RegionsPaintInsideTheirPolygonOnly) {
  const Arena arena = testing::marker_arena({{1.0, 1.0}}, 0.2);
  auto map = FloorMap::build(arena, {.resolution_m = 0.005, .margin_m = 0.2, .levels = 1});
  ASSERT_TRUE(map);
  const Vec2 inside = map->world_to_raster({1.05, 0.95});
  const Vec2 outside = map->world_to_raster({1.15, 1.0});
  EXPECT_EQ(
      map->raster().at<std::uint8_t>(static_cast<int>(inside.y()), static_cast<int>(inside.x())),
      240);
  EXPECT_EQ(
      map->raster().at<std::uint8_t>(static_cast<int>(outside.y()), static_cast<int>(outside.x())),
      40);
}

TEST(FloorMap, RejectsBadRegionsAndTextures) {
  Arena arena;
  arena.regions.push_back({.name = "line", .polygon_m = {{0, 0}, {1, 1}}});
  EXPECT_FALSE(FloorMap::build(arena));
  arena.regions.clear();
  arena.floor.contrast = -1.0;
  EXPECT_FALSE(FloorMap::build(arena));
  arena.floor.contrast = 1.0;
  arena.floor.kind = TextureKind::kImage;  // no image given
  EXPECT_FALSE(FloorMap::build(arena));
}

}  // namespace
}  // namespace fbpf::core::sim
