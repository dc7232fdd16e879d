#include "daemon/world/paper_setup.hpp"

#include <cmath>
#include <random>
#include <utility>

#include "core/fbpf/params.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/vision/calibration_file.hpp"
#include "daemon/common/config.hpp"
#include "drivers/platform/read_file.hpp"

namespace fbpf::world {

namespace vision = core::vision;
using core::sim::TrialSetup;

core::sim::TrialInput trial_input(std::uint64_t experiment_seed, int trial) {
  std::seed_seq seq{static_cast<std::uint32_t>(experiment_seed),
                    static_cast<std::uint32_t>(experiment_seed >> 32),
                    static_cast<std::uint32_t>(trial)};
  std::mt19937_64 rng(seq);
  std::normal_distribution<double> normal(0.0, 1.0);
  core::sim::TrialInput input;
  input.seed = rng();
  input.start_offset_m = {kStartSigmaM * normal(rng), kStartSigmaM * normal(rng)};
  input.yaw_offset_rad = kStartYawSigmaDeg * M_PI / 180.0 * normal(rng);
  return input;
}

Expected<vision::CameraParams> load_calibration(const std::filesystem::path& path) {
  auto text = drivers::platform::read_file(path, config::kMaxTextFileBytes);
  if (!text) {
    return Unexpected(text.error());
  }
  auto file = vision::parse_calibration(*text, path.string());
  if (!file) {
    return Unexpected(file.error());
  }
  return file->params;
}

Expected<TrialSetup> paper_setup(const ArenaFile& arena, const core::sim::FloorMap& floor,
                                 const vision::CameraParams& camera, double timeout_s) {
  TrialSetup s;
  s.arena = &arena.arena;
  s.floor = &floor;
  s.camera = camera;
  s.photometric = arena.photometric;
  // The renderer's tables for this camera, built once: every trial's renderer shares them.
  auto model = vision::CameraModel::create(camera);
  if (!model) {
    return Unexpected(model.error());
  }
  auto geometry = core::sim::RenderGeometry::create(*model, s.photometric);
  if (!geometry) {
    return Unexpected(geometry.error());
  }
  s.render_geometry = std::move(*geometry);
  s.timeout_s = timeout_s;
  // The fence around the arena (the controller's default is sized for the paper's 4 m × 3 m).
  s.control.geofence.x_min_m = -0.3;
  s.control.geofence.y_min_m = -0.3;
  s.control.geofence.x_max_m = arena.arena.size_m.x() + 0.3;
  s.control.geofence.y_max_m = arena.arena.size_m.y() + 0.3;
  if (auto ok = core::pf::validate(s.field); !ok) {
    return Unexpected(ok.error());
  }
  return s;
}

Expected<World> load_world(const std::filesystem::path& arena,
                           const std::filesystem::path& calibration, double timeout_s) {
  auto loaded = load_arena(arena);
  if (!loaded) {
    return Unexpected(loaded.error());
  }
  auto camera = load_calibration(calibration);
  if (!camera) {
    return Unexpected(camera.error());
  }
  World w;
  w.arena = std::make_unique<ArenaFile>(std::move(*loaded));
  auto built = core::sim::FloorMap::build(w.arena->arena);
  if (!built) {
    return make_error(arena.string() + ": " + built.error().message);
  }
  w.floor = std::make_unique<core::sim::FloorMap>(std::move(*built));
  auto setup = paper_setup(*w.arena, *w.floor, *camera, timeout_s);
  if (!setup) {
    return Unexpected(setup.error());
  }
  w.setup = std::move(*setup);
  return w;
}

}  // namespace fbpf::world
