// The summary's corner strength: what decides which surfaces hold the tracker's N features.
#include <gtest/gtest.h>

#include "daemon/fbpf/experiment_report.hpp"

namespace fbpf::tool {
namespace {

constexpr double kResolutionM = 0.002;
constexpr double kPixelM = 0.40 / 348.67;  // the experiment's camera at 0.40 m
constexpr double kNoise = 2.5;

core::sim::Texture texture(core::sim::TextureKind kind, double contrast, double scale_m) {
  core::sim::Texture t;
  t.kind = kind;
  t.mean = 125.0;
  t.contrast = contrast;
  t.scale_m = scale_m;
  t.seed = 3;
  return t;
}

double strength(const core::sim::Texture& t, int& selected) {
  return surface_corner_strength(t, kResolutionM, kPixelM, kNoise, vision::TrackerConfig{},
                                 selected);
}

TEST(SurfaceCornerStrength, PlainFloorHasNoCornerAboveTheTrackersFloor) {
  int selected = -1;
  EXPECT_EQ(strength(texture(core::sim::TextureKind::kPlain, 1.5, 0.05), selected), 0.0);
  EXPECT_EQ(selected, 0);
}

TEST(SurfaceCornerStrength, TexturesFillTheFeatureSetAndGrowWithContrast) {
  const vision::TrackerConfig tracker;
  int weak_n = 0;
  int strong_n = 0;
  const double weak = strength(texture(core::sim::TextureKind::kGravel, 20.0, 0.012), weak_n);
  const double strong = strength(texture(core::sim::TextureKind::kGravel, 40.0, 0.012), strong_n);
  EXPECT_EQ(weak_n, tracker.max_features);
  EXPECT_EQ(strong_n, tracker.max_features);
  EXPECT_GT(weak, tracker.min_eigen_floor);
  // A min eigenvalue of the gradient matrix: about the square of the contrast.
  EXPECT_GT(strong, 2.5 * weak);
  EXPECT_LT(strong, 6.0 * weak);
}

// Contrast alone does not say it: crisp sparse dots beat a woven pile of the same contrast
// (the cause of other-side.toml's first stall, where the goal carpet never got a feature).
TEST(SurfaceCornerStrength, SpeckleOutranksWovenPileOfEqualContrast) {
  int n = 0;
  const double speckle = strength(texture(core::sim::TextureKind::kSpeckle, 38.0, 0.010), n);
  const double pile = strength(texture(core::sim::TextureKind::kCarpet, 38.0, 0.015), n);
  EXPECT_GT(speckle, 3.0 * pile);
}

}  // namespace
}  // namespace fbpf::tool
