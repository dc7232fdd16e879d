// The potential field's cost: v̄ for 100 features, and a full 720×480 field map.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "bench/summary.hpp"
#include "core/fbpf/field_map.hpp"
#include "core/fbpf/potential_field.hpp"

namespace {

using fbpf::core::pf::Feature;
using fbpf::core::pf::Vec2;

constexpr int kWidthPx = 720;
constexpr int kHeightPx = 480;

std::vector<Feature> random_features(std::size_t n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, kWidthPx);
  std::uniform_real_distribution<double> v(0.0, kHeightPx);
  std::vector<Feature> features(n);
  for (auto& f : features) {
    f.p_px = Vec2(u(rng), v(rng));
  }
  return features;
}

fbpf::core::pf::PotentialField paper_field() {
  return fbpf::core::pf::PotentialField::create(fbpf::core::pf::FieldParams{}).value();
}

void BM_vbar(benchmark::State& state) {
  const auto features = random_features(static_cast<std::size_t>(state.range(0)));
  const auto field = paper_field();
  const Vec2 goal(0.8, -0.6);
  const Vec2 pc(360.0, 240.0);
  for (auto _ : state) {
    auto r = field.evaluate(features, goal, pc);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_vbar)->Arg(100)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_fieldmap(benchmark::State& state) {
  const auto features = random_features(100);
  const auto field = paper_field();
  const fbpf::core::pf::FieldMapSpec spec{
      .width_px = kWidthPx, .height_px = kHeightPx, .step_px = static_cast<int>(state.range(0))};
  fbpf::core::pf::FieldMap map;
  for (auto _ : state) {
    fbpf::core::pf::compute_field_map(field, features, Vec2(0.8, -0.6), spec, map);
    benchmark::DoNotOptimize(map.cells.data());
  }
  state.counters["evals"] = static_cast<double>(map.cells.size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(map.cells.size()));
}
BENCHMARK(BM_fieldmap)->Arg(1)->Apply(fbpf::bench::median_of<3, benchmark::kMillisecond>);

}  // namespace

int main(int argc, char** argv) {
  return fbpf::bench::run_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    const double vbar = fbpf::bench::real_ns(f, "BM_vbar/100");
    const double map_ns = fbpf::bench::real_ns(f, "BM_fieldmap/1");
    const double evals = fbpf::bench::counter(f, "BM_fieldmap/1", "evals");
    char line[128];
    std::snprintf(line, sizeof line, "vbar_100_ns=%.1f fieldmap_ns_per_eval=%.1f", vbar,
                  map_ns / evals);
    return std::string(line);
  });
}
