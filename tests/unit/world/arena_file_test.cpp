#include "daemon/world/arena_file.hpp"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/sim/floor_map.hpp"

namespace fbpf::world {
namespace {

const std::filesystem::path kArenas = std::filesystem::path(FBPF_SOURCE_DIR) / "config/arenas";

TEST(ArenaFile, EveryShippedArenaLoadsAndSaysWhyItIsShapedSo) {
  int count = 0;
  bool fails = false;
  for (const auto& entry : std::filesystem::directory_iterator(kArenas)) {
    if (entry.path().extension() != ".toml") continue;
    auto arena = load_arena(entry.path());
    ASSERT_TRUE(arena) << arena.error().message;
    EXPECT_FALSE(arena->arena.why.empty()) << entry.path();
    EXPECT_GE(arena->arena.regions.size(), 2U) << entry.path();
    // The premise needs a camera low enough that straight flight loses the carpets.
    EXPECT_GE(arena->arena.flight_height_m, 0.35) << entry.path();
    EXPECT_LE(arena->arena.flight_height_m, 0.5) << entry.path();
    fails = fails || entry.path().stem().string().ends_with("-fails");
    ++count;
  }
  EXPECT_GE(count, 4);
  EXPECT_TRUE(fails) << "one arena must be made to fail (*-fails.toml)";
}

TEST(ArenaFile, ReadsEveryKey) {
  const std::string text = R"(
name = "t"
why = "because"
size_m = [3.0, 2.0]
start_m = [0.4, 1.0]
goal_m = [2.6, 1.0]
goal_radius_m = 0.2
flight_height_m = 0.45
start_yaw_deg = 90
[floor]
kind = "plain"
mean = 100
contrast = 1.0
scale_m = 0.04
seed = 5
[camera]
noise_sigma = 3.0
gain = 1.1
vignetting = 0.1
blur_sigma_px = 0.5
interlaced = true
[region.b]
kind = "tiles"
points_m = [1.0, 1.0,  2.0, 1.0,  1.5, 1.8]
[region.a]
kind = "wood"
rect_m = [0.0, 0.0, 1.0, 1.0]
)";
  auto a = parse_arena(text, "test.toml");
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->arena.name, "t");
  EXPECT_EQ(a->arena.size_m, core::sim::Vec2(3.0, 2.0));
  EXPECT_NEAR(a->arena.start_yaw_rad, M_PI / 2.0, 1e-12);
  EXPECT_EQ(a->arena.floor.seed, 5U);
  EXPECT_EQ(a->photometric.field, core::vision::Field::kInterlaced);
  EXPECT_DOUBLE_EQ(a->photometric.noise_sigma, 3.0);
  ASSERT_EQ(a->arena.regions.size(), 2U);
  EXPECT_EQ(a->arena.regions[0].name, "b");  // file order, not name order
  EXPECT_EQ(a->arena.regions[0].polygon_m.size(), 3U);
  EXPECT_EQ(a->arena.regions[1].texture.kind, core::sim::TextureKind::kWood);
  EXPECT_EQ(a->arena.regions[1].polygon_m.size(), 4U);
}

void expect_error(const std::string& text, const std::string& fragment) {
  auto a = parse_arena(text, "bad.toml");
  ASSERT_FALSE(a) << text;
  EXPECT_NE(a.error().message.find(fragment), std::string::npos) << a.error().message;
}

TEST(ArenaFile, ErrorsNameTheFileTheLineAndTheKey) {
  expect_error("size_m = [4.0, 3.0]\nbogus = 1\n", "bad.toml:2: arena.bogus: unknown key");
  expect_error("[floor]\nkind = \"lava\"\n", "floor.kind");
  expect_error("[floor]\ncontrast = -2\n", "floor.contrast");
  expect_error("[region.x]\nkind = \"gravel\"\n", "region.x.rect_m");
  expect_error("[region.x]\npoints_m = [0, 0, 1, 1, 2]\n", "region.x.points_m");
  expect_error("[region.x]\nrect_m = [0, 0, 1]\n", "region.x.rect_m");
  expect_error("goal_m = [9.0, 1.0]\n", "inside the arena");
  expect_error("[camera]\nvignetting = 1.0\n", "camera.vignetting");
  expect_error("[region.x]\nkind = \"image\"\nrect_m = [0, 0, 1, 1]\n", "image");
  expect_error("size_m = [4.0, 3.0\n", "bad.toml:");
}

// issue 18: an arena names images beside itself, never elsewhere on the host.
TEST(ArenaFile, ImagePathsStayInsideTheArenasFolder) {
  for (const char* image : {"/etc/passwd", "../secret.png", "textures/../../secret.png"}) {
    const std::string text = std::string("[region.x]\nkind = \"image\"\nimage = \"") + image +
                             "\"\nrect_m = [0, 0, 1, 1]\n";
    expect_error(text, "bad.toml:3");
    expect_error(text, "region.x.image");
    expect_error(text, "must be a relative path inside the arena file's folder");
  }
}

TEST(ArenaFile, ShippedDefaultArenaBuildsItsFloor) {
  auto a = load_arena(kArenas / "paper.toml");
  ASSERT_TRUE(a) << a.error().message;
  auto floor = core::sim::FloorMap::build(a->arena, {.resolution_m = 0.004, .levels = 2});
  ASSERT_TRUE(floor) << floor.error().message;
  EXPECT_EQ(floor->levels().size(), 2U);
}

}  // namespace
}  // namespace fbpf::world
