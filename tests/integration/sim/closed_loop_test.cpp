// The closed loop in CI: the real tracker, potential field and controller flying the simulated
// vehicle. Short flights only (the whole file stays well under a minute).
#include "core/sim/closed_loop.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon/world/modes.hpp"
#include "daemon/world/paper_setup.hpp"
#include "drivers/platform/read_file.hpp"
#include "tests/support/run_command.hpp"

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

// Every setpoint of a flight goes to the vehicle as CRTP bytes read by the firmware model: one
// legacy RPYT packet per control tick, nothing the firmware would refuse.
TEST(ClosedLoop, EverySetpointFliesThroughTheCrtpBytes) {
  const World w = load(kSource / "tests/integration/sim/short.toml");
  auto r = core::sim::run_trial(w.setup, trial_input(3, 0));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->metrics.reached) << r->metrics.end;
  const core::sim::FirmwareCounts& link = r->link;
  const auto ticks = static_cast<std::uint64_t>(std::llround(r->timing.sim_s * 100.0));
  EXPECT_NEAR(static_cast<double>(link.rpyt), static_cast<double>(ticks), 1.0);
  EXPECT_EQ(link.packets, link.rpyt);
  EXPECT_EQ(link.malformed + link.unsupported + link.other + link.resets, 0U);
}

// Negates one f32 of the legacy RPYT packets on the wire (offset 0 roll, 4 pitch), from the
// `from`-th packet on.
struct Flip {
  std::uint64_t from = 0;
  std::uint64_t seen = 0;
};
template <std::size_t kOffset>
void flip_rpyt_float(void* context, core::proto::crtp::Packet& p) {
  auto& flip = *static_cast<Flip*>(context);
  if (p.is(core::proto::crtp::Port::kCommander, 0) && p.size == 14 && flip.seen++ >= flip.from) {
    p.data[kOffset + 3] ^= 0x80;  // the sign bit of a little-endian IEEE-754 float
  }
}

// The proof that the sign path is flown: the paper arena's fbpf flight, and the same flight with
// a sign flipped on the wire (what a wrong sign in the adapter would send) from the moment it is
// sent to the goal. The lockstep loop is deterministic, so both are the same flight up to there.
// (A flipped yaw-rate sign still reaches the goal, spinning: the world-frame velocity loop
// rotates with the measured yaw. Its sign is proven by the adapter tests, SetpointSigns.)
TEST(ClosedLoop, AFlippedSignOnTheWireFailsTheFlight) {
  World w = load(kSource / "config/arenas/paper.toml");
  find_mode("fbpf")->apply(w.setup);
  const core::sim::TrialInput input = trial_input(1, 0);
  auto good = core::sim::run_trial(w.setup, input);
  ASSERT_TRUE(good) << good.error().message;
  ASSERT_TRUE(good->metrics.reached && good->metrics.localized) << good->metrics.end;
  // One RPYT packet per 10 ms control tick from t = 0: the packets sent before the goal command.
  const double nav_start_s = good->timing.sim_s - good->metrics.time_s;
  const auto before_goal = static_cast<std::uint64_t>(std::floor(nav_start_s * 100.0));
  using Tap = void (*)(void*, core::proto::crtp::Packet&);
  for (const auto& [name, tap] : {std::pair<const char*, Tap>{"roll", &flip_rpyt_float<0>},
                                  std::pair<const char*, Tap>{"pitch", &flip_rpyt_float<4>}}) {
    Flip flip{.from = before_goal};
    core::sim::TrialSetup flipped = w.setup;
    flipped.uplink = {.on_packet = tap, .context = &flip};
    auto bad = core::sim::run_trial(flipped, input);
    ASSERT_TRUE(bad) << bad.error().message;
    EXPECT_GT(flip.seen, flip.from) << name << ": the flip never applied";
    EXPECT_FALSE(bad->metrics.reached) << name << " flipped, yet: " << bad->metrics.end;
  }
}

std::string slurp(const std::filesystem::path& p) {
  auto text = drivers::platform::read_file(p, 16 << 20);
  return text ? *text : text.error().message;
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
  // The second run prints its summary as JSON (issue 19, point 5), and only that, on stdout.
  int status = -1;
  const std::string printed =
      test::run_command(base + (out / "b").string() + " --json", status, /*with_stderr=*/true);
  ASSERT_EQ(status, 0) << printed;
  ASSERT_GT(printed.size(), 1U);
  const std::string body = printed.substr(0, printed.size() - 1);
  const auto report = nlohmann::json::parse(body.substr(body.rfind('\n') + 1));
  EXPECT_EQ(report["trials"], 4);
  EXPECT_EQ(report["seed"], 5);
  ASSERT_EQ(report["modes"].size(), 2U);
  EXPECT_EQ(report["modes"][0]["mode"], "straight");
  EXPECT_EQ(report["modes"][1]["trials"], 2);
  EXPECT_EQ(report["results"][1], (out / "b" / "samples.csv").string());
  EXPECT_EQ(printed.find('\r'), std::string::npos) << "a progress bar on a pipe";
  const std::string a = slurp(out / "a" / "trials.csv");
  EXPECT_EQ(a.rfind("mode,trial,seed,reached,localized,min_inliers,time_s,path_m", 0), 0U);
  EXPECT_EQ(a, slurp(out / "b" / "trials.csv"));
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 5);  // header + 2 modes × 2 trials
  // The data behind the figures: the samples of every trial, the same per seed.
  const std::string samples = slurp(out / "a" / "samples.csv");
  EXPECT_EQ(samples.rfind("mode,trial,t_s,x_m,y_m,z_m,inliers,vbar,lambda\n", 0), 0U);
  EXPECT_EQ(samples, slurp(out / "b" / "samples.csv"));
  EXPECT_GT(std::count(samples.begin(), samples.end(), '\n'), 4 * 10) << "samples of 4 trials";
  for (const char* trial_start : {"\nstraight,0,", "\nstraight,1,", "\nfbpf,0,", "\nfbpf,1,"}) {
    EXPECT_NE(samples.find(trial_start), std::string::npos) << trial_start;
  }
  for (const char* figure : {"top_view.png", "inliers.png", "top_fbpf.png", "summary.md"}) {
    EXPECT_TRUE(std::filesystem::exists(out / "a" / figure)) << figure;
  }
  // The summary says that the setpoints went through the CRTP bytes, with the packet counts.
  const std::string summary = slurp(out / "a" / "summary.md");
  EXPECT_NE(summary.find("Every setpoint went through CRTP"), std::string::npos);
  EXPECT_EQ(summary.find(" 0 legacy RPYT"), std::string::npos);
  EXPECT_NE(summary.find("; 0 not flown"), std::string::npos);
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace fbpf::world
