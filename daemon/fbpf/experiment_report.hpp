// What `fbpf experiment` writes: DIR/trials.csv (one row per trial), DIR/summary.md (the table
// per mode, the arena and its surfaces' contrast against the camera noise, the cost), the PNG
// figures (the arena from above with every trajectory coloured by inlier count, as the paper's
// Fig. 5c and 6; inliers over time per mode) and the table for stdout.
// Thread context: thread-bound (the tool's main thread).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/common/expected.hpp"
#include "core/sim/floor_map.hpp"
#include "daemon/fbpf/experiment.hpp"

namespace fbpf::tool {

struct ModeSummary {
  std::string mode;
  int trials = 0;
  int reached = 0;
  int localized = 0;
  int reached_localized = 0;
  double median_min_inliers = 0.0;
  double mean_time_s = 0.0;
  double mean_path_m = 0.0;
  double mean_stall_s = 0.0;
  double mean_reversals = 0.0;
};

[[nodiscard]] std::vector<ModeSummary> summarize(const ExperimentResult& result);

// What the experiment cost, summed over its trials.
struct ExperimentCost {
  double sim_s = 0.0;    // simulated time
  double trial_s = 0.0;  // the trials' thread time
  double frames = 0.0;
  double render_ns = 0.0;  // thread time
  double track_ns = 0.0;
  // Simulated seconds per wall second of the whole experiment (all workers), and per thread
  // second of one trial on one thread.
  [[nodiscard]] double real_time_factor(double wall_s) const {
    return wall_s > 0.0 ? sim_s / wall_s : 0.0;
  }
  [[nodiscard]] double trial_real_time_factor() const {
    return trial_s > 0.0 ? sim_s / trial_s : 0.0;
  }
};

[[nodiscard]] ExperimentCost experiment_cost(const ExperimentResult& result);

// The uplink packets the simulated firmware read over every trial, and one sentence saying
// that every setpoint went through the CRTP encoder and the firmware's reading.
[[nodiscard]] core::sim::FirmwareCounts wire_counts(const ExperimentResult& result);
[[nodiscard]] std::string wire_sentence(const core::sim::FirmwareCounts& counts);

// The leading columns are fixed: mode,trial,seed,reached,localized,min_inliers,time_s,path_m.
[[nodiscard]] std::string trials_csv(const ExperimentResult& result);
// The per-mode table in Markdown.
[[nodiscard]] std::string mode_table(const std::vector<ModeSummary>& summary);
[[nodiscard]] std::string summary_markdown(const ExperimentResult& result,
                                           const core::sim::FloorMap& floor);

// How strongly a surface competes for the tracker's N features: the median Shi-Tomasi strength
// (cornerMinEigenVal units, as TrackerConfig::min_eigen_floor) of the N corners the tracker's
// detector selects in a camera frame filled with the texture, seen at the image centre's pixel
// footprint `pixel_m` with the camera noise; `selected` receives how many passed the thresholds.
// The paper's selection takes the N globally strongest corners of the frame, so a route whose
// corners are much weaker than a carpet's beside it (or a goal carpet weaker than the route
// leading to it) never enters the feature set (docs/experiment.md, finding 4).
[[nodiscard]] double surface_corner_strength(const core::sim::Texture& texture, double resolution_m,
                                             double pixel_m, double noise_sigma,
                                             const core::vision::TrackerConfig& tracker,
                                             int& selected);

// Writes trials.csv, summary.md, top_view.png, top_<mode>.png and inliers.png into `dir`.
// Returns the paths of the figures.
[[nodiscard]] Expected<std::vector<std::filesystem::path>> write_report(
    const ExperimentResult& result, const core::sim::FloorMap& floor,
    const std::filesystem::path& dir);

// Each trial as a flight log (docs/flight-log.md), DIR/MODE-TRIAL.mcap: /config (the arena, the
// mode, the seed), /control and /vision a sample (true position, λ; inliers), /flight (the
// trial's end). Times: nanoseconds from the goal command. Returns the paths.
[[nodiscard]] Expected<std::vector<std::filesystem::path>> write_trial_logs(
    const ExperimentResult& result, const std::filesystem::path& dir);

// The arena from above as the experiment's top views draw it, with one flown path (world x, y,
// metres) and a band with `title` and `line` on top (`fbpf sim`'s live flight).
[[nodiscard]] cv::Mat path_top_view(const core::sim::Arena& arena, const core::sim::FloorMap& floor,
                                    const std::vector<core::sim::Vec2>& path_m,
                                    const std::string& title, const std::string& line);

// Two figures side by side, scaled to the taller one's height, a white gap between.
[[nodiscard]] cv::Mat side_by_side(const cv::Mat& left, const cv::Mat& right);

}  // namespace fbpf::tool
