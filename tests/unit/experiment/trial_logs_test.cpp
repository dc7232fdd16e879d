// The experiment's per-trial flight logs (`fbpf experiment --flight-logs`; docs/flight-log.md):
// the format and topics of fbpfd's, read back by the project's reader.
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "core/log/mcap_reader.hpp"
#include "daemon/fbpf/experiment_report.hpp"
#include "daemon/world/arena_file.hpp"

namespace fbpf::tool {
namespace {

TEST(TrialLogs, EachTrialIsAFlightLogWithTheDaemonsTopics) {
  auto arena =
      world::load_arena(std::filesystem::path(FBPF_SOURCE_DIR) / "config/arenas/paper.toml");
  ASSERT_TRUE(arena) << arena.error().message;
  ExperimentResult result;
  result.arena = std::make_unique<world::ArenaFile>(std::move(*arena));
  for (int k = 0; k < 2; ++k) {
    TrialRecord r;
    r.mode = "fbpf";
    r.trial = k;
    r.result.metrics.reached = k == 0;
    r.result.metrics.localized = true;
    r.result.metrics.end = k == 0 ? "goal" : "timeout";
    for (int i = 0; i < 50; ++i) {
      r.result.samples.push_back({.t_s = 0.1 * i,
                                  .position_m = {0.1 * i, 1.0, 0.4},
                                  .inliers = 60 + i,
                                  .vbar = 1.0,
                                  .lambda = 0.1});
    }
    result.trials.push_back(std::move(r));
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("fbpf_trial_logs_" + std::to_string(::getpid()));
  auto paths = write_trial_logs(result, dir);
  ASSERT_TRUE(paths) << paths.error().message;
  ASSERT_EQ(paths->size(), 2U);
  EXPECT_EQ((*paths)[1].filename(), "fbpf-1.mcap");
  std::ifstream in((*paths)[1], std::ios::binary);
  const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in),
                                        std::istreambuf_iterator<char>()};
  auto f = core::log::read_mcap(bytes);
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_TRUE(f->complete);
  EXPECT_EQ(f->channels.size(), 9U);  // every topic of fbpfd's log, most of them empty
  std::map<std::string, int> counts;
  nlohmann::json outcome;
  for (const auto& m : f->messages) {
    const std::string topic = f->channel(m.channel_id)->topic;
    ++counts[topic];
    if (topic == "/flight") outcome = nlohmann::json::parse(m.data);
  }
  EXPECT_EQ(counts["/control"], 50);
  EXPECT_EQ(counts["/vision"], 50);
  EXPECT_EQ(counts["/config"], 1);
  EXPECT_EQ(outcome["reason"], "timeout");
  EXPECT_EQ(outcome["goals_reached"], 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fbpf::tool
