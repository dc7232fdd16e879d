// `fbpf experiment`: the paper's experiment in the simulated world (docs/design.md §4 item 7).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "daemon/fbpf/commands.hpp"
#include "daemon/fbpf/experiment.hpp"
#include "daemon/fbpf/experiment_report.hpp"
#include "daemon/world/paper_setup.hpp"
#include "daemon/world/premise_probe.hpp"

namespace fbpf::tool {

namespace {

struct ExperimentCli {
  std::string arena = "config/arenas/paper.toml";
  std::string calibration = "config/calibration/sim_fisheye_120.yaml";
  std::string modes;
  std::string out = "out/experiment";
  int trials = 10;
  std::uint64_t seed = 1;
  int threads = 2;
  double timeout_s = 60.0;
  bool probe = false;
  bool json = false;
  bool flight_logs = false;
};

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// Progress on a terminal only: a log or a pipe gets no carriage returns.
void progress_bar(int done, int total) {
  static int shown = -1;
  static const bool terminal = ::isatty(STDERR_FILENO) == 1;
  if (!terminal || done == shown) {
    return;
  }
  shown = done;
  constexpr int kWidth = 40;
  const int filled = total > 0 ? kWidth * done / total : kWidth;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r[%s] %d/%d trials", bar.c_str(), done, total);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

// --probe: inliers along the straight line (does the arena make the premise hold?).
int run_probe(const ExperimentCli& cli) {
  auto loaded = world::load_world(resolve(cli.arena), resolve(cli.calibration), cli.timeout_s);
  if (!loaded) {
    std::cerr << "fbpf experiment: " << loaded.error().message << '\n';
    return 2;
  }
  auto samples = world::probe_straight_line(loaded->setup, 0.3);
  if (!samples) {
    std::cerr << "fbpf experiment: " << samples.error().message << '\n';
    return 2;
  }
  std::cout << "along_m min_inliers (per 0.1 m, camera level at "
            << loaded->arena->arena.flight_height_m << " m)\n";
  int bin = -1;
  int low = 0;
  for (const world::ProbeSample& s : *samples) {
    const int b = static_cast<int>(s.along_m / 0.1);
    if (b != bin) {
      if (bin >= 0) std::cout << bin * 0.1 << ' ' << low << '\n';
      bin = b;
      low = s.inliers;
    }
    low = std::min(low, s.inliers);
  }
  std::cout << bin * 0.1 << ' ' << low << '\n';
  return 0;
}

int run(const ExperimentCli& cli) {
  // Trials run on their own threads: OpenCV's inner thread pool would only fight them.
  cv::setNumThreads(1);
  if (cli.probe) {
    return run_probe(cli);
  }
  ExperimentOptions options{.arena = resolve(cli.arena),
                            .calibration = resolve(cli.calibration),
                            .trials = cli.trials,
                            .seed = cli.seed,
                            .modes = split(cli.modes),
                            .threads = cli.threads,
                            .timeout_s = cli.timeout_s};
  std::unique_ptr<core::sim::FloorMap> floor;
  spdlog::info("experiment: arena {}, {} trials per mode, seed {}, {} threads",
               options.arena.string(), options.trials, options.seed, options.threads);
  auto result = run_experiment(options, floor, progress_bar);
  if (!result) {
    std::cerr << "fbpf experiment: " << result.error().message << '\n';
    return 2;
  }
  auto figures = write_report(*result, *floor, cli.out);
  if (!figures) {
    std::cerr << "fbpf experiment: " << figures.error().message << '\n';
    return 1;
  }
  std::size_t flight_logs = 0;
  const std::filesystem::path logs_dir = std::filesystem::path(cli.out) / "logs";
  if (cli.flight_logs) {
    auto logs = write_trial_logs(*result, logs_dir);
    if (!logs) {
      std::cerr << "fbpf experiment: " << logs.error().message << '\n';
      return 1;
    }
    flight_logs = logs->size();
  }
  const ExperimentCost cost = experiment_cost(*result);
  if (cli.json) {
    using json = nlohmann::ordered_json;
    const std::filesystem::path out(cli.out);
    json modes = json::array();
    for (const ModeSummary& m : summarize(*result)) {
      modes.push_back({{"mode", m.mode},
                       {"trials", m.trials},
                       {"reached", m.reached},
                       {"localized", m.localized},
                       {"reached_localized", m.reached_localized},
                       {"median_min_inliers", m.median_min_inliers},
                       {"mean_time_s", m.mean_time_s},
                       {"mean_path_m", m.mean_path_m},
                       {"mean_stall_s", m.mean_stall_s},
                       {"mean_reversals", m.mean_reversals}});
    }
    json figure_paths = json::array();
    for (const auto& f : *figures) {
      figure_paths.push_back(f.string());
    }
    const json report = {{"arena", result->arena->arena.name},
                         {"arena_file", options.arena.string()},
                         {"seed", options.seed},
                         {"modes", modes},
                         {"trials", result->trials.size()},
                         {"sim_s", cost.sim_s},
                         {"wall_s", result->wall_s},
                         {"threads", result->threads},
                         {"results",
                          {(out / "trials.csv").string(), (out / "samples.csv").string(),
                           (out / "summary.md").string()}},
                         {"figures", figure_paths},
                         {"flight_logs", cli.flight_logs ? json(logs_dir.string()) : json(nullptr)},
                         {"flight_log_count", flight_logs}};
    std::cout << report.dump() << '\n';
    return 0;
  }
  std::cout << "arena " << result->arena->arena.name << " (" << options.arena.string() << ")\n\n"
            << mode_table(summarize(*result)) << '\n'
            << result->trials.size() << " trials, " << std::fixed << std::setprecision(1)
            << cost.sim_s << " s simulated in " << result->wall_s << " s on " << result->threads
            << " threads (" << cost.real_time_factor(result->wall_s)
            << "x real time; one trial on one thread: " << cost.trial_real_time_factor() << "x)\n"
            << wire_sentence(wire_counts(*result)) << '\n'
            << "results: " << (std::filesystem::path(cli.out) / "trials.csv").string() << ", "
            << (std::filesystem::path(cli.out) / "samples.csv").string() << ", "
            << (std::filesystem::path(cli.out) / "summary.md").string() << '\n'
            << "figures:";
  for (const auto& f : *figures) {
    std::cout << ' ' << f.string();
  }
  std::cout << '\n';
  if (cli.flight_logs) {
    std::cout << flight_logs << " flight logs (docs/flight-log.md; `fbpf log info`) in "
              << logs_dir.string() << '\n';
  }
  return 0;
}

}  // namespace

void add_experiment_command(CLI::App& app, int& exit_code) {
  auto cli = std::make_shared<ExperimentCli>();
  CLI::App* sub = app.add_subcommand(
      "experiment",
      "Fly the paper's experiment in simulation: N trials per mode, metrics, figures");
  sub->add_option("--arena", cli->arena,
                  "Arena file (config/arenas/*.toml); a relative path not found here is read "
                  "from the source tree, " FBPF_SOURCE_DIR)
      ->capture_default_str();
  sub->add_option("--calib", cli->calibration,
                  "Camera calibration (OpenCV YAML/XML, ROS camera_info YAML or Kalibr "
                  "camchain); relative as --arena")
      ->capture_default_str();
  sub->add_option("--trials", cli->trials, "Trials per mode")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  sub->add_option("--seed", cli->seed, "Experiment seed")->capture_default_str();
  sub->add_option("--modes", cli->modes,
                  "Comma-separated modes: straight, fbpf, fbpf-fmodel, fbpf-repulsive, "
                  "fbpf-adaptive, fbpf-grid (default: all)");
  sub->add_option("--out", cli->out, "Output directory")->capture_default_str();
  sub->add_option("--threads", cli->threads, "Trials run in parallel")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  sub->add_option("--timeout", cli->timeout_s, "Navigation time limit per trial, s")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 600.0));
  sub->add_flag("--json", cli->json,
                "The summary as one JSON object: per mode, the cost, the files written");
  sub->add_flag("--flight-logs", cli->flight_logs,
                "Also write each trial as a flight log, OUT/logs/MODE-TRIAL.mcap, the format of "
                "fbpfd's (docs/flight-log.md), read by `fbpf log`");
  sub->add_flag("--probe", cli->probe,
                "Only print the inliers along the straight line (checks an arena's premise)");
  sub->callback([cli, &exit_code] { exit_code = run(*cli); });
}

}  // namespace fbpf::tool
