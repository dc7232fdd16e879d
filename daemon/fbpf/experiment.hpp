// The paper's experiment in simulation (`fbpf experiment`): N trials per mode on one arena,
// perturbed starts and noise, each a closed-loop flight of the real tracker, potential field
// and controller (core/sim/closed_loop.hpp). Trial i of every mode uses the same seed, so modes
// are compared on the same perturbations.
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
#include "daemon/fbpf/arena_file.hpp"

namespace fbpf::tool {

namespace vision = core::vision;

// One way of flying, as a change to the paper's setup.
struct Mode {
  std::string name;
  std::string description;
  std::function<void(core::sim::TrialSetup&)> apply;
};

// straight, fbpf, fbpf-fmodel, fbpf-repulsive, fbpf-adaptive, fbpf-grid.
[[nodiscard]] const std::vector<Mode>& experiment_modes();
[[nodiscard]] const Mode* find_mode(const std::string& name);

// The weight of the repulsive charge of outliers in fbpf-repulsive (the paper's future work;
// not a paper parameter, fixed here for every arena).
constexpr double kRepulsiveWeight = 0.25;
// Start perturbation: normal, per axis, and of the start yaw.
constexpr double kStartSigmaM = 0.03;
constexpr double kStartYawSigmaDeg = 2.0;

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
  std::unique_ptr<ArenaFile> arena;  // owned here: `base` points into it
  core::sim::TrialSetup base;        // the paper's setup (mode fbpf), for reports
  std::vector<TrialRecord> trials;   // mode by mode in the order asked, trial by trial
  std::vector<std::string> modes;
  double wall_s = 0.0;
  int threads = 1;
};

// The paper's setup for an arena: tracker and controller defaults, the [fbpf] field params, and
// the renderer's geometry for `camera` (built here once, shared by the trials).
[[nodiscard]] Expected<core::sim::TrialSetup> paper_setup(const ArenaFile& arena,
                                                          const core::sim::FloorMap& floor,
                                                          const vision::CameraParams& camera,
                                                          double timeout_s);

// Loads the arena and calibration, builds the floor, runs every trial. `progress(done, total)`
// is called on the calling thread while trials run. The floor map is kept in `floor`.
[[nodiscard]] Expected<ExperimentResult> run_experiment(
    const ExperimentOptions& options, std::unique_ptr<core::sim::FloorMap>& floor,
    const std::function<void(int done, int total)>& progress);

// The trial's seed and perturbation: the same for every mode.
[[nodiscard]] core::sim::TrialInput trial_input(std::uint64_t experiment_seed, int trial);

// The arena author's check of the premise: the camera flown kinematically (level, at the flight
// height, `speed_mps`) along the straight line from start to goal, the tracker on every frame.
// Returns (distance along the line in m, inliers) per frame.
struct ProbeSample {
  double along_m = 0.0;
  int inliers = 0;
};
[[nodiscard]] Expected<std::vector<ProbeSample>> probe_straight_line(
    const core::sim::TrialSetup& setup, double speed_mps);

[[nodiscard]] Expected<vision::CameraParams> load_calibration(const std::filesystem::path& path);

}  // namespace fbpf::tool
