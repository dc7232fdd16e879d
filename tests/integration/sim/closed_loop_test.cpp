// The closed loop in CI: the real tracker, potential field and controller flying the simulated
// vehicle. Short flights only (the whole file stays well under a minute).
#include "core/sim/closed_loop.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "daemon/world/modes.hpp"
#include "daemon/world/paper_setup.hpp"

namespace fbpf::world {
namespace {

const std::filesystem::path kSource(FBPF_SOURCE_DIR);

World load(const std::filesystem::path& arena_path) {
  auto w = load_world(arena_path, kSource / "config/calibration/sim_fisheye_120.yaml", 40.0);
  EXPECT_TRUE(w) << w.error().message;
  return std::move(*w);
}

TEST(ClosedLoop, SameSeedSameFlightOtherSeedOtherFlight) {
  const World w = load(kSource / "tests/integration/sim/short.toml");
  const core::sim::TrialInput input = trial_input(7, 0);
  auto a = core::sim::run_trial(w.setup, input);
  auto b = core::sim::run_trial(w.setup, input);
  core::sim::TrialInput other = input;
  other.seed += 1;
  auto c = core::sim::run_trial(w.setup, other);
  ASSERT_TRUE(a && b && c) << (a ? "" : a.error().message);
  EXPECT_TRUE(a->metrics.reached) << a->metrics.end;
  EXPECT_TRUE(a->metrics.localized);
  ASSERT_EQ(a->samples.size(), b->samples.size());
  ASSERT_FALSE(a->samples.empty());
  for (std::size_t i = 0; i < a->samples.size(); ++i) {
    EXPECT_EQ(a->samples[i].position_m, b->samples[i].position_m) << i;
    EXPECT_EQ(a->samples[i].inliers, b->samples[i].inliers) << i;
  }
  EXPECT_EQ(a->metrics.time_s, b->metrics.time_s);
  EXPECT_EQ(a->metrics.path_m, b->metrics.path_m);
  // Other noise, other flight (the same start: only the seed differs).
  bool differs = a->samples.size() != c->samples.size();
  for (std::size_t i = 0; !differs && i < a->samples.size(); ++i) {
    differs = a->samples[i].position_m != c->samples[i].position_m;
  }
  EXPECT_TRUE(differs);
}

// The paper's result on the default arena, one flight each: the straight flight loses
// localization over the plain floor, the potential field follows the rug to the goal.
TEST(ClosedLoop, PaperArenaFbpfReachesLocalizedStraightLosesLocalization) {
  World w = load(kSource / "config/arenas/paper.toml");
  core::sim::TrialSetup straight = w.setup;
  find_mode("straight")->apply(straight);
  core::sim::TrialSetup fbpf = w.setup;
  find_mode("fbpf")->apply(fbpf);
  const core::sim::TrialInput input = trial_input(1, 0);
  Expected<core::sim::TrialResult> s = make_error("not run");
  std::thread other([&] { s = core::sim::run_trial(straight, input); });
  auto f = core::sim::run_trial(fbpf, input);
  other.join();
  ASSERT_TRUE(s && f);
  EXPECT_TRUE(s->metrics.reached) << s->metrics.end;
  EXPECT_FALSE(s->metrics.localized);
  EXPECT_LT(s->metrics.min_inliers, 30);
  EXPECT_TRUE(f->metrics.reached) << f->metrics.end;
  EXPECT_TRUE(f->metrics.localized) << "min inliers " << f->metrics.min_inliers;
  // It went round: a longer path than the 3 m straight line, away from it.
  EXPECT_GT(f->metrics.path_m, 3.2);
  double farthest = 0.0;
  for (const auto& sample : f->samples) {
    farthest = std::max(farthest, sample.position_m.y() - w.arena->arena.start_m.y());
  }
  EXPECT_GT(farthest, 0.6);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// `fbpf experiment` twice with the same seed writes the same trials.csv.
TEST(ClosedLoop, ExperimentToolIsDeterministicPerSeed) {
  const std::filesystem::path tool = std::filesystem::path(FBPF_BINARY_DIR) / "daemon/fbpf/fbpf";
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("fbpf_experiment_test_" + std::to_string(getpid()));
  const std::string base = tool.string() + " experiment --arena " +
                           (kSource / "tests/integration/sim/short.toml").string() +
                           " --trials 2 --modes straight,fbpf --seed 5 --timeout 20 --out ";
  ASSERT_EQ(std::system((base + (out / "a").string() + " > /dev/null 2>&1").c_str()), 0);
  ASSERT_EQ(std::system((base + (out / "b").string() + " > /dev/null 2>&1").c_str()), 0);
  const std::string a = slurp(out / "a" / "trials.csv");
  EXPECT_EQ(a.rfind("mode,trial,seed,reached,localized,min_inliers,time_s,path_m", 0), 0U);
  EXPECT_EQ(a, slurp(out / "b" / "trials.csv"));
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 5);  // header + 2 modes × 2 trials
  for (const char* figure : {"top_view.png", "inliers.png", "top_fbpf.png", "summary.md"}) {
    EXPECT_TRUE(std::filesystem::exists(out / "a" / figure)) << figure;
  }
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace fbpf::world
