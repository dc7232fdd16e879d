// Cost of the simulated world: one camera frame rendered (fisheye 720x480, the floor pyramid,
// noise; progressive and interlaced) over a textured arena, and one simulated second of the
// quadrotor's dynamics at 1 kHz. Ends with `summary: render_ms=... ...`.
#include <cstdio>
#include <string>

#include <benchmark/benchmark.h>

#include "bench/summary.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/floor_map.hpp"
#include "core/sim/quadrotor.hpp"

namespace {

using fbpf::core::sim::Arena;
using fbpf::core::sim::CameraIntrinsics;
using fbpf::core::sim::CameraRenderer;
using fbpf::core::sim::FloorMap;
using fbpf::core::sim::Mat3;
using fbpf::core::sim::TextureKind;
using fbpf::core::sim::Vec2;

const FloorMap& textured_floor() {
  static const FloorMap floor = [] {
    Arena arena;
    arena.floor = {.kind = TextureKind::kPlain, .mean = 128.0, .contrast = 1.5, .scale_m = 0.05};
    arena.regions.push_back(
        {.name = "gravel",
         .polygon_m = {{1.0, 1.0}, {3.0, 1.0}, {3.0, 2.0}, {1.0, 2.0}},
         .texture = {
             .kind = TextureKind::kGravel, .mean = 120.0, .contrast = 40.0, .scale_m = 0.012}});
    return *FloorMap::build(arena);
  }();
  return floor;
}

CameraIntrinsics fisheye() {
  CameraIntrinsics k;
  k.fx = 348.67;
  k.fy = 316.97;
  k.distortion = {-0.015, 0.002, 0.0, 0.0};
  return k;
}

Mat3 downward() {
  Mat3 r;
  r << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  return r;
}

void BM_render(benchmark::State& state) {
  const bool interlaced = state.range(0) != 0;
  auto renderer = CameraRenderer::create(fisheye(), {.interlaced = interlaced}, 1);
  const FloorMap& floor = textured_floor();
  cv::Mat image;
  double x = 1.5;
  for (auto _ : state) {
    x += 0.01;
    if (x > 2.5) x = 1.5;
    const auto pose = fbpf::core::sim::camera_pose({x, 1.5, 0.45}, Mat3::Identity(), downward());
    renderer->render(floor, pose, pose, image);
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_render)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

// A trial's set-up of its renderer: every pixel's ray, footprint and vignetting, the noise table.
void BM_renderer_create(benchmark::State& state) {
  for (auto _ : state) {
    auto renderer = CameraRenderer::create(fisheye(), {}, 1);
    benchmark::DoNotOptimize(renderer->intrinsics().width_px);
  }
}
BENCHMARK(BM_renderer_create)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

void BM_dynamics_second(benchmark::State& state) {
  fbpf::core::sim::QuadrotorState s;
  s.position_m = {1.0, 1.0, 0.5};
  auto q = fbpf::core::sim::Quadrotor::create({}, s);
  const std::uint16_t hover = q->hover_command();
  for (auto _ : state) {
    for (int i = 0; i < 100; ++i) {
      q->advance({.roll_deg = 1.0, .pitch_deg = -1.0, .thrust = hover}, 0.01);
    }
    benchmark::DoNotOptimize(q->state().position_m.data());
  }
}
BENCHMARK(BM_dynamics_second)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace

int main(int argc, char** argv) {
  textured_floor();  // built before timing
  return fbpf::bench::run_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    char line[200];
    std::snprintf(line, sizeof line,
                  "render_ms=%.3f render_interlaced_ms=%.3f renderer_create_ms=%.1f "
                  "dynamics_us_per_sim_s=%.1f",
                  fbpf::bench::real_ns(f, "BM_render/0") / 1e6,
                  fbpf::bench::real_ns(f, "BM_render/1") / 1e6,
                  fbpf::bench::real_ns(f, "BM_renderer_create") / 1e6,
                  fbpf::bench::real_ns(f, "BM_dynamics_second") / 1e3);
    return std::string(line);
  });
}
