// The paper's experiment in simulation (`fbpf experiment`): N trials per mode on one arena,
// perturbed starts and noise, each a closed-loop flight of the real tracker, potential field
// and controller (core/sim/closed_loop.hpp) in the world of daemon/world (arena, paper setup,
// modes, trial inputs). Trial i of every mode uses the same seed, so modes are compared on the
// same perturbations.
// Thread context: run_experiment() runs trials on its own worker threads and calls `progress`
// on the calling thread.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/common/expected.hpp"
#include "core/sim/closed_loop.hpp"
#include "daemon/world/arena_file.hpp"

namespace fbpf::tool {

namespace vision = core::vision;

struct ExperimentOptions {
  std::filesystem::path arena;
  std::filesystem::path calibration;
  int trials = 10;
  std::uint64_t seed = 1;
  std::vector<std::string> modes;  // names; empty = all
  int threads = 2;
  double timeout_s = 60.0;
};

struct TrialRecord {
  std::string mode;
  int trial = 0;
  std::uint64_t seed = 0;
  core::sim::TrialInput input;
  core::sim::TrialResult result;
};

struct ExperimentResult {
  std::unique_ptr<world::ArenaFile> arena;  // owned here: `base` points into it
  core::sim::TrialSetup base;               // the paper's setup (mode fbpf), for reports
  std::vector<TrialRecord> trials;          // mode by mode in the order asked, trial by trial
  std::vector<std::string> modes;
  double wall_s = 0.0;
  int threads = 1;
};

// Loads the arena and calibration, builds the floor, runs every trial. `progress(done, total)`
// is called on the calling thread while trials run. The floor map is kept in `floor`.
[[nodiscard]] Expected<ExperimentResult> run_experiment(
    const ExperimentOptions& options, std::unique_ptr<core::sim::FloorMap>& floor,
    const std::function<void(int done, int total)>& progress);

}  // namespace fbpf::tool
