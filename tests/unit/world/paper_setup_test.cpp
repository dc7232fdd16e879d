// The world the experiment and a live simulator fly: loading it whole, the paper's setup over
// the arena, the modes as changes to that setup, and the per-trial perturbation.
#include "daemon/world/paper_setup.hpp"

#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "daemon/world/modes.hpp"

namespace fbpf::world {
namespace {

const std::filesystem::path kSource(FBPF_SOURCE_DIR);
const std::filesystem::path kArena = kSource / "tests/integration/sim/short.toml";
const std::filesystem::path kCalibration = kSource / "config/calibration/sim_fisheye_120.yaml";

TEST(World, LoadsTheArenaTheFloorAndThePapersSetupThatPointsIntoThem) {
  auto loaded = load_world(kArena, kCalibration, 25.0);
  ASSERT_TRUE(loaded) << loaded.error().message;
  // Moving the world keeps the setup's pointers valid: they point at what the World holds.
  const World w = std::move(*loaded);
  ASSERT_TRUE(w.arena && w.floor);
  EXPECT_EQ(w.setup.arena, &w.arena->arena);
  EXPECT_EQ(w.setup.floor, w.floor.get());
  EXPECT_EQ(w.arena->arena.name, "short");
  EXPECT_DOUBLE_EQ(w.setup.timeout_s, 25.0);
  EXPECT_EQ(w.setup.photometric.noise_sigma, w.arena->photometric.noise_sigma);
  // The fence is the arena's, 0.3 m out; the renderer's geometry is built once, for the trials.
  EXPECT_DOUBLE_EQ(w.setup.control.geofence.x_min_m, -0.3);
  EXPECT_DOUBLE_EQ(w.setup.control.geofence.x_max_m, w.arena->arena.size_m.x() + 0.3);
  EXPECT_DOUBLE_EQ(w.setup.control.geofence.y_max_m, w.arena->arena.size_m.y() + 0.3);
  EXPECT_TRUE(w.setup.render_geometry);
}

TEST(World, MissingFilesAreClearErrors) {
  auto no_arena = load_world(kSource / "no/such/arena.toml", kCalibration, 10.0);
  ASSERT_FALSE(no_arena);
  EXPECT_NE(no_arena.error().message.find("arena.toml: cannot read: No such file or directory"),
            std::string::npos)
      << no_arena.error().message;
  auto no_camera = load_world(kArena, kSource / "no/such/camera.yaml", 10.0);
  ASSERT_FALSE(no_camera);
  EXPECT_NE(no_camera.error().message.find("camera.yaml: cannot read: No such file or directory"),
            std::string::npos)
      << no_camera.error().message;
  auto not_a_calibration = load_calibration(kArena);
  EXPECT_FALSE(not_a_calibration);
}

TEST(Modes, EachNamedModeChangesThePapersSetupItsOwnWay) {
  auto w = load_world(kArena, kCalibration, 10.0);
  ASSERT_TRUE(w) << w.error().message;
  const core::sim::TrialSetup& base = w->setup;
  std::set<std::string> names;
  for (const Mode& m : experiment_modes()) {
    EXPECT_TRUE(names.insert(m.name).second) << m.name;
    EXPECT_EQ(find_mode(m.name), &m);
    EXPECT_FALSE(m.description.empty()) << m.name;
  }
  EXPECT_EQ(names, (std::set<std::string>{"straight", "fbpf", "fbpf-fmodel", "fbpf-repulsive",
                                          "fbpf-adaptive", "fbpf-grid"}));
  EXPECT_EQ(find_mode("fbpf-lazy"), nullptr);
  EXPECT_EQ(mode_names(), "straight, fbpf, fbpf-fmodel, fbpf-repulsive, fbpf-adaptive, fbpf-grid");
  const auto with = [&](const char* name) {
    core::sim::TrialSetup s = base;
    find_mode(name)->apply(s);
    return s;
  };
  EXPECT_DOUBLE_EQ(with("straight").field.lambda, 1.0);
  EXPECT_DOUBLE_EQ(with("fbpf").field.lambda, base.field.lambda);
  EXPECT_LT(base.field.lambda, 1.0);
  EXPECT_EQ(with("fbpf-fmodel").tracker.model, core::vision::InlierModel::kFundamental);
  EXPECT_NE(base.tracker.model, core::vision::InlierModel::kFundamental);
  EXPECT_DOUBLE_EQ(with("fbpf-repulsive").field.repulsive_weight, kRepulsiveWeight);
  EXPECT_TRUE(with("fbpf-adaptive").control.shaping.lambda_adapt.enabled);
  EXPECT_FALSE(base.control.shaping.lambda_adapt.enabled);
  EXPECT_EQ(with("fbpf-grid").tracker.selection, core::vision::FeatureSelection::kGrid);
  EXPECT_NE(base.tracker.selection, core::vision::FeatureSelection::kGrid);
}

TEST(TrialInput, SameTrialSameInputOtherTrialOrSeedOtherInput) {
  const core::sim::TrialInput a = trial_input(1, 0);
  const core::sim::TrialInput b = trial_input(1, 0);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.start_offset_m, b.start_offset_m);
  EXPECT_EQ(a.yaw_offset_rad, b.yaw_offset_rad);
  EXPECT_NE(trial_input(1, 1).seed, a.seed);
  EXPECT_NE(trial_input(2, 0).seed, a.seed);
  // The high half of the experiment seed counts too.
  EXPECT_NE(trial_input(1 + (std::uint64_t{1} << 32), 0).seed, a.seed);
  // Perturbations of the configured size: none beyond 6 sigma in 200 trials.
  for (int i = 0; i < 200; ++i) {
    const core::sim::TrialInput t = trial_input(9, i);
    EXPECT_LT(std::abs(t.start_offset_m.x()), 6.0 * kStartSigmaM);
    EXPECT_LT(std::abs(t.start_offset_m.y()), 6.0 * kStartSigmaM);
    EXPECT_LT(std::abs(t.yaw_offset_rad), 6.0 * kStartYawSigmaDeg * M_PI / 180.0);
  }
}

}  // namespace
}  // namespace fbpf::world
