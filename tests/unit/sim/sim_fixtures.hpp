// Shared fixtures of the core/sim tests: the shipped lens and small arenas.
#pragma once

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "core/sim/arena.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/floor_map.hpp"

namespace fbpf::core::sim::testing {

// The lens of config/calibration/sim_fisheye_120.yaml.
inline vision::CameraParams shipped_fisheye_params() {
  vision::CameraParams k;
  k.lens = vision::LensModel::kFisheyeKannalaBrandt;
  k.fx_px = 348.67;
  k.fy_px = 316.97;
  k.cx_px = 359.5;
  k.cy_px = 239.5;
  k.distortion = {-0.015, 0.002, 0.0, 0.0};
  k.distortion_count = 4;
  return k;
}

// The camera model of valid parameters.
inline vision::CameraModel camera_of(const vision::CameraParams& params) {
  return *vision::CameraModel::create(params);
}

inline vision::CameraModel shipped_fisheye() {
  return camera_of(shipped_fisheye_params());
}

// The mounting of fbpf's vehicle (core/fbpf downward_camera_rotation(): image u = −y body,
// v = −x body, optical axis = −z body), written out so the tests do not borrow the code.
inline Mat3 downward_mounting() {
  Mat3 r;
  r << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  return r;
}

// A dark, perfectly flat floor with bright square markers (side `marker_m`) at `markers`.
inline Arena marker_arena(const std::vector<Vec2>& markers, double marker_m) {
  Arena arena;
  arena.floor = {.kind = TextureKind::kPlain, .mean = 40.0, .contrast = 0.0, .scale_m = 0.01};
  int n = 0;
  for (const Vec2& m : markers) {
    const double h = marker_m / 2.0;
    arena.regions.push_back(
        {.name = "marker" + std::to_string(n++),
         .polygon_m = {m + Vec2(-h, -h), m + Vec2(h, -h), m + Vec2(h, h), m + Vec2(-h, h)},
         .texture = {.kind = TextureKind::kPlain, .mean = 240.0, .contrast = 0.0}});
  }
  return arena;
}

// The noise tests' scene: a plain floor of grey 100 with no texture, seen level from 0.45 m
// above (2.0, 1.5) through the shipped fisheye with photometric noise `noise_sigma` (seeded by
// `noise_seed`) and no vignetting, so that every pixel reads 100 plus noise.
struct NoiseScene {
  Expected<FloorMap> floor;
  Expected<CameraRenderer> renderer;
  CameraPose pose;

  // One frame (both fields from `pose`); floor and renderer must be valid.
  void render(cv::Mat& out) { renderer->render(*floor, pose, pose, out); }
};

inline NoiseScene noise_scene(double noise_sigma, std::uint64_t noise_seed) {
  Arena arena;
  arena.floor = {.kind = TextureKind::kPlain, .mean = 100.0, .contrast = 0.0};
  return {.floor = FloorMap::build(arena, {.margin_m = 0.6}),
          .renderer = CameraRenderer::create(
              shipped_fisheye(), {.noise_sigma = noise_sigma, .vignetting = 0.0}, noise_seed),
          .pose = camera_pose({2.0, 1.5, 0.45}, Mat3::Identity(), downward_mounting())};
}

}  // namespace fbpf::core::sim::testing
