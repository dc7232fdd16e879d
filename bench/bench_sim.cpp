// Cost of the simulated world: one camera frame rendered (fisheye 720x480, the floor pyramid,
// noise; progressive and interlaced; the AVX2 rows and the portable ones side by side, their
// repetitions interleaved) over a textured arena, a renderer's set-up, and one simulated second
// of the quadrotor's dynamics. Ends with `summary: render_ms=... ...`.
#include <cstdio>
#include <string>

#include <benchmark/benchmark.h>

#include "bench/summary.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/floor_map.hpp"
#include "core/sim/quadrotor.hpp"
#include "tests/unit/sim/sim_fixtures.hpp"

namespace fbpf::core::sim {
namespace {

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

// Args: interlaced (0/1), AVX2 (1, where the CPU has it) or the portable rows (0).
void BM_render(benchmark::State& state) {
  const bool interlaced = state.range(0) != 0;
  auto renderer =
      CameraRenderer::create(testing::shipped_fisheye(),
                             {.field = interlaced ? fbpf::core::vision::Field::kInterlaced
                                                  : fbpf::core::vision::Field::kProgressive},
                             1);
  if (state.range(1) == 0) {
    renderer->disable_avx2();
  } else if (!renderer->uses_avx2()) {
    state.SkipWithError("this CPU has no AVX2");
    return;
  }
  const FloorMap& floor = textured_floor();
  cv::Mat image;
  double x = 1.5;
  for (auto _ : state) {
    x += 0.01;
    if (x > 2.5) x = 1.5;
    const auto pose = camera_pose({x, 1.5, 0.45}, Mat3::Identity(), testing::downward_mounting());
    renderer->render(floor, pose, pose, image);
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_render)->Args({0, 1})->Args({1, 1})->Args({0, 0})->Apply(
    fbpf::bench::median_of<5, benchmark::kMillisecond>);

// A renderer's set-up. Arg 0: with a geometry of its own (solving the nodes' rays, footprints,
// vignetting, then the noise table); 1: on a geometry built once and shared by the renderers of
// an experiment's trials (the noise table alone).
void BM_renderer_create(benchmark::State& state) {
  const fbpf::core::vision::CameraModel camera = testing::shipped_fisheye();
  const auto shared = *fbpf::core::sim::RenderGeometry::create(camera, {});
  // Another trial's renderer on the geometry lives meanwhile, as in an experiment.
  const auto other = CameraRenderer::create(shared, {}, 2);
  for (auto _ : state) {
    auto renderer = state.range(0) != 0 ? CameraRenderer::create(shared, {}, 1)
                                        : CameraRenderer::create(camera, {}, 1);
    benchmark::DoNotOptimize(renderer->camera().width_px());
  }
}
BENCHMARK(BM_renderer_create)
    ->Arg(0)
    ->Arg(1)
    ->Apply(fbpf::bench::median_of<3, benchmark::kMillisecond>);

void BM_dynamics_second(benchmark::State& state) {
  QuadrotorState s;
  s.position_m = {1.0, 1.0, 0.5};
  auto q = Quadrotor::create({}, s);
  const std::uint16_t hover = q->hover_command();
  for (auto _ : state) {
    for (int i = 0; i < 100; ++i) {
      q->advance({.roll_rad = 0.0175, .pitch_rad = 0.0175, .thrust = hover}, 0.01);
    }
    benchmark::DoNotOptimize(q->state().position_m.data());
  }
}
BENCHMARK(BM_dynamics_second)->Apply(fbpf::bench::median_of<3, benchmark::kMicrosecond>);

}  // namespace
}  // namespace fbpf::core::sim

int main(int argc, char** argv) {
  fbpf::core::sim::textured_floor();  // built before timing
  return fbpf::bench::run_interleaved_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    const double render = fbpf::bench::real_ns(f, "BM_render/0/1");
    const double portable = fbpf::bench::real_ns(f, "BM_render/0/0");
    char line[320];
    std::snprintf(line, sizeof line,
                  "render_ms=%.3f render_interlaced_ms=%.3f render_portable_ms=%.3f "
                  "render_avx2_speedup=%.2f renderer_create_ms=%.1f "
                  "renderer_create_shared_ms=%.1f dynamics_us_per_sim_s=%.1f",
                  render / 1e6, fbpf::bench::real_ns(f, "BM_render/1/1") / 1e6, portable / 1e6,
                  portable / render, fbpf::bench::real_ns(f, "BM_renderer_create/0") / 1e6,
                  fbpf::bench::real_ns(f, "BM_renderer_create/1") / 1e6,
                  fbpf::bench::real_ns(f, "BM_dynamics_second") / 1e3);
    return std::string(line);
  });
}
