// The cost of one flight-control step: navigating with the potential field over 100 features
// (the heaviest path: field, shaping, loops, failsafes), and hovering (no field).
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "bench/summary.hpp"
#include "core/common/units.hpp"
#include "core/control/flight_controller.hpp"

namespace {

using namespace fbpf::core::control;
using fbpf::core::kNsPerMs;
using fbpf::core::kNsPerS;
namespace pf = fbpf::core::pf;

constexpr std::int64_t kStepNs = 10 * kNsPerMs;

pf::ImageBodyMap camera() {
  Eigen::Matrix3d k;
  k << 208.0, 0.0, 360.0, 0.0, 208.0, 240.0, 0.0, 0.0, 1.0;
  return pf::ImageBodyMap::create(k, pf::downward_camera_rotation()).value();
}

struct Flight {
  FlightController controller =
      FlightController::create(ControlParams{}, pf::FieldParams{}, camera()).value();
  std::vector<pf::Feature> features;
  PoseInput pose;
  VisionInput vision;
  std::int64_t t_ns = kNsPerS;

  explicit Flight(bool navigate) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 720.0);
    std::uniform_real_distribution<double> v(0.0, 480.0);
    for (int i = 0; i < 100; ++i) {
      features.push_back({.p_px = Vec2(u(rng), v(rng)), .inlier = true});
    }
    pose.valid = true;
    pose.position_m = Vec3(1.0, 1.5, 0.0);
    vision.valid = true;
    vision.features = features;
    vision.inlier_count = features.size();
    Command takeoff;
    takeoff.kind = CommandKind::kTakeOff;
    tick(takeoff);
    pose.position_m.z() = 0.5;
    while (controller.state() != FlightState::kHovering) {
      tick({});
    }
    if (navigate) {
      Command go;
      go.kind = CommandKind::kGoTo;
      go.goal_xy_m = Vec2(4.0, 1.5);
      tick(go);
    }
  }

  StepOutput tick(const Command& command) {
    t_ns += kStepNs;
    pose.stamp_ns = t_ns;
    vision.stamp_ns = t_ns;
    return controller.step(t_ns, pose, vision, command);
  }
};

void BM_step(benchmark::State& state) {
  Flight flight(state.range(0) != 0);
  const Command none;
  for (auto _ : state) {
    StepOutput out = flight.tick(none);
    benchmark::DoNotOptimize(out);
  }
  state.counters["navigating"] = flight.controller.state() == FlightState::kNavigating ? 1.0 : 0.0;
}
BENCHMARK(BM_step)->Arg(1)->Arg(0)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

int main(int argc, char** argv) {
  return fbpf::bench::run_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    const double navigating = fbpf::bench::real_ns(f, "BM_step/1");
    const double hovering = fbpf::bench::real_ns(f, "BM_step/0");
    // CPU time beside real time: on a loaded shared machine real time includes preemption.
    const auto cpu = [&f](const char* name) { return fbpf::bench::cpu_ns(f, name); };
    char line[200];
    std::snprintf(line, sizeof line,
                  "step_ns=%.1f step_cpu_ns=%.1f step_hover_ns=%.1f step_hover_cpu_ns=%.1f "
                  "field_share=%.2f",
                  navigating, cpu("BM_step/1"), hovering, cpu("BM_step/0"),
                  (navigating - hovering) / navigating);
    return std::string(line);
  });
}
