// The arena author's check of the paper's premise on an arena: the camera flown kinematically
// (level, at the flight height, `speed_mps`) along the straight line from start to goal, the
// tracker on every frame. `fbpf experiment --probe` prints it.
// Thread context: any (no shared state).
#pragma once

#include <vector>

#include "core/common/expected.hpp"
#include "core/sim/closed_loop.hpp"

namespace fbpf::world {

struct ProbeSample {
  double along_m = 0.0;  // distance along the line from the start
  int inliers = 0;
};

// One sample per frame after the first.
[[nodiscard]] Expected<std::vector<ProbeSample>> probe_straight_line(
    const core::sim::TrialSetup& setup, double speed_mps);

}  // namespace fbpf::world
