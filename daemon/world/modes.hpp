// The ways of flying that `fbpf experiment` compares (and a live simulator can fly), each a
// change to the paper's setup (daemon/world/paper_setup.hpp).
// Thread context: any (the list is built once and never changes).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/sim/closed_loop.hpp"

namespace fbpf::world {

// One way of flying, as a change to the paper's setup.
struct Mode {
  std::string name;
  std::string description;
  std::function<void(core::sim::TrialSetup&)> apply;
};

// straight, fbpf, fbpf-fmodel, fbpf-repulsive, fbpf-adaptive, fbpf-grid.
[[nodiscard]] const std::vector<Mode>& experiment_modes();
// The mode called `name`, or null.
[[nodiscard]] const Mode* find_mode(const std::string& name);
// Every mode's name, comma-separated (for error messages).
[[nodiscard]] std::string mode_names();

// The weight of the repulsive charge of outliers in fbpf-repulsive (the paper's future work;
// not a paper parameter, fixed here for every arena).
constexpr double kRepulsiveWeight = 0.25;

}  // namespace fbpf::world
