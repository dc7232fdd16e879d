// The paper's experiment as a simulated world (docs/design.md §4 item 7): an arena file, the
// camera calibration, the floor built from them and the paper's setup of a closed-loop trial,
// and the perturbation of trial i. `fbpf experiment` flies trials in it; a live simulator flies
// the same world.
// Thread context: thread-bound (start-up); the World is immutable once loaded.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>

#include "core/common/expected.hpp"
#include "core/sim/closed_loop.hpp"
#include "core/sim/floor_map.hpp"
#include "core/vision/camera_model.hpp"
#include "daemon/world/arena_file.hpp"

namespace fbpf::world {

// Start perturbation: normal, per axis, and of the start yaw.
constexpr double kStartSigmaM = 0.03;
constexpr double kStartYawSigmaDeg = 2.0;

// The paper's setup for an arena: tracker and controller defaults, the [fbpf] field params, and
// the renderer's geometry for `camera` (built here once, shared by the trials).
[[nodiscard]] Expected<core::sim::TrialSetup> paper_setup(const ArenaFile& arena,
                                                          const core::sim::FloorMap& floor,
                                                          const core::vision::CameraParams& camera,
                                                          double timeout_s);

// The trial's seed and perturbation: the same for every mode.
[[nodiscard]] core::sim::TrialInput trial_input(std::uint64_t experiment_seed, int trial);

// An OpenCV calibration file (YAML/XML) as the camera's parameters.
[[nodiscard]] Expected<core::vision::CameraParams> load_calibration(
    const std::filesystem::path& path);

// An arena with its floor and the paper's setup over them. `setup` points into `arena` and
// `floor`, which are held by pointer so that a World can be moved.
struct World {
  std::unique_ptr<ArenaFile> arena;
  std::unique_ptr<core::sim::FloorMap> floor;
  core::sim::TrialSetup setup;
};

// Loads the arena and the calibration, builds the floor, sets the paper's setup up.
[[nodiscard]] Expected<World> load_world(const std::filesystem::path& arena,
                                         const std::filesystem::path& calibration,
                                         double timeout_s);

}  // namespace fbpf::world
