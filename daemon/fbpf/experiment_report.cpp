#include "daemon/fbpf/experiment_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/vision/corners.hpp"
#include "daemon/common/flight_log_topics.hpp"
#include "daemon/world/modes.hpp"

namespace fbpf::tool {

namespace {

using core::sim::FloorMap;
using core::sim::Vec2;

// The inlier scale of the figures: red at 0, yellow at the loss threshold, green at 100.
cv::Scalar inlier_colour(int inliers, int threshold) {
  const double full = 100.0;
  double r = 0.0;
  double g = 0.0;
  if (inliers < threshold) {
    const double k = std::clamp(inliers / static_cast<double>(threshold), 0.0, 1.0);
    r = 230.0;
    g = 40.0 + 170.0 * k;
  } else {
    const double k = std::clamp((inliers - threshold) / (full - threshold), 0.0, 1.0);
    r = 230.0 * (1.0 - k);
    g = 210.0 - 40.0 * k;
  }
  return {20.0, g, r};  // BGR
}

std::string fixed(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

std::string percent(int n, int of) {
  return of > 0 ? fixed(100.0 * n / of, 0) + " %" : "-";
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale,
              const cv::Scalar& colour = {20, 20, 20}, int thickness = 1) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

// The border of arena floor every top view shows around the arena.
constexpr double kTopViewBorderM = 0.15;

// The arena from above at `metres_per_px`, cropped to the arena plus a border, dimmed.
struct TopView {
  cv::Mat image;
  double metres_per_px = 0.0;
  Vec2 origin_m;  // world point at pixel (0, 0)'s centre... top-left corner
  cv::Point px(const Vec2& p) const {
    return {static_cast<int>(std::lround((p.x() - origin_m.x()) / metres_per_px)),
            static_cast<int>(std::lround((origin_m.y() - p.y()) / metres_per_px))};
  }
};

TopView top_view(const FloorMap& floor, double border_m) {
  // The pyramid level nearest to 4 mm per pixel.
  std::size_t level = 0;
  while (level + 1 < floor.levels().size() &&
         floor.resolution_m() * static_cast<double>(1 << (level + 1)) <= 0.0041) {
    ++level;
  }
  const double res = floor.resolution_m() * static_cast<double>(1 << level);
  const cv::Mat& raster = floor.levels()[level];
  const Vec2 top_left(-border_m, floor.size_m().y() + border_m);
  const Vec2 r0 = floor.world_to_raster(top_left) / static_cast<double>(1 << level);
  const int w = static_cast<int>(std::lround((floor.size_m().x() + 2 * border_m) / res));
  const int h = static_cast<int>(std::lround((floor.size_m().y() + 2 * border_m) / res));
  const cv::Rect roi = cv::Rect(static_cast<int>(r0.x()), static_cast<int>(r0.y()), w, h) &
                       cv::Rect(0, 0, raster.cols, raster.rows);
  TopView view;
  cv::Mat grey;
  raster(roi).convertTo(grey, CV_8U, 0.6, 90.0);  // dimmed: the trajectories stand out
  cv::cvtColor(grey, view.image, cv::COLOR_GRAY2BGR);
  view.metres_per_px = res;
  view.origin_m = top_left;
  // Arena outline.
  cv::rectangle(view.image, view.px({0.0, floor.size_m().y()}), view.px({floor.size_m().x(), 0.0}),
                {90, 90, 90}, 1, cv::LINE_AA);
  return view;
}

void draw_colour_bar(cv::Mat& image, cv::Point at, int width, int threshold) {
  for (int i = 0; i < width; ++i) {
    const int inliers = static_cast<int>(std::lround(100.0 * i / (width - 1)));
    cv::line(image, at + cv::Point(i, 0), at + cv::Point(i, 12), inlier_colour(inliers, threshold));
  }
  cv::rectangle(image, at, at + cv::Point(width - 1, 12), {60, 60, 60});
  for (int mark : {0, threshold, 100}) {
    const int x = at.x + (width - 1) * mark / 100;
    cv::line(image, {x, at.y + 12}, {x, at.y + 16}, {40, 40, 40});
    put_text(image, std::to_string(mark), {x - 8, at.y + 30}, 0.45);
  }
  put_text(image, "inliers", {at.x + width + 8, at.y + 12}, 0.5);
}

// Start and goal on a top view, as every top view marks them.
void draw_start_goal(TopView& view, const core::sim::Arena& arena) {
  const auto radius = [&](double m) {
    return std::max(2, static_cast<int>(std::lround(m / view.metres_per_px)));
  };
  cv::circle(view.image, view.px(arena.start_m), radius(0.04), {200, 80, 20}, 2, cv::LINE_AA);
  cv::circle(view.image, view.px(arena.goal_m), radius(arena.goal_radius_m), {200, 80, 20}, 2,
             cv::LINE_AA);
  put_text(view.image, "start", view.px(arena.start_m) + cv::Point(-22, radius(0.04) + 18), 0.55,
           {200, 80, 20}, 2);
  put_text(view.image, "goal",
           view.px(arena.goal_m) + cv::Point(-18, radius(arena.goal_radius_m) + 18), 0.55,
           {200, 80, 20}, 2);
}

// The view under a white band with the title and a second line; with `threshold` > 0 the
// band carries the inlier colour bar too.
cv::Mat with_band(const cv::Mat& view, const std::string& title, const std::string& line,
                  int threshold) {
  cv::Mat band(70, view.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  put_text(band, title, {10, 26}, 0.75, {20, 20, 20}, 2);
  put_text(band, line, {10, 54}, 0.5);
  if (threshold > 0) {
    draw_colour_bar(band, {band.cols - 300, 20}, 200, threshold);
  }
  cv::Mat out;
  cv::vconcat(band, view, out);
  return out;
}

cv::Mat mode_top_view(const ExperimentResult& result, const FloorMap& floor,
                      const std::string& mode, const ModeSummary& summary) {
  const core::sim::Arena& arena = result.arena->arena;
  TopView view = top_view(floor, kTopViewBorderM);
  const int threshold = result.base.localization.min_inliers;
  for (const TrialRecord& r : result.trials) {
    if (r.mode != mode) continue;
    const auto& samples = r.result.samples;
    for (std::size_t i = 1; i < samples.size(); ++i) {
      cv::line(view.image, view.px(samples[i - 1].position_m.head<2>()),
               view.px(samples[i].position_m.head<2>()),
               inlier_colour(samples[i].inliers, threshold), 3, cv::LINE_AA);
    }
  }
  draw_start_goal(view, arena);
  return with_band(view.image, arena.name + ": " + mode,
                   std::to_string(summary.reached_localized) + "/" +
                       std::to_string(summary.trials) + " reached with localization kept; " +
                       std::to_string(summary.localized) + "/" + std::to_string(summary.trials) +
                       " localized",
                   threshold);
}

cv::Mat inlier_panel(const ExperimentResult& result, const std::string& mode, double t_max_s,
                     int max_inliers) {
  const int w = 640;
  const int h = 300;
  const int left = 55;
  const int right = 15;
  const int top = 35;
  const int bottom = 40;
  cv::Mat panel(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const int pw = w - left - right;
  const int ph = h - top - bottom;
  const auto px = [&](double t_s, double inliers) {
    return cv::Point(left + static_cast<int>(std::lround(pw * t_s / t_max_s)),
                     top + ph - static_cast<int>(std::lround(ph * inliers / max_inliers)));
  };
  cv::rectangle(panel, {left, top}, {left + pw, top + ph}, {120, 120, 120});
  for (int y = 0; y <= max_inliers; y += 20) {
    cv::line(panel, px(0, y), px(t_max_s, y), {235, 235, 235});
    put_text(panel, std::to_string(y), px(0, y) + cv::Point(-35, 5), 0.4);
  }
  const double tick = t_max_s > 40 ? 10.0 : 5.0;
  for (double t = 0; t <= t_max_s + 1e-9; t += tick) {
    put_text(panel, fixed(t, 0), px(t, 0) + cv::Point(-6, 18), 0.4);
  }
  put_text(panel, "time since the goal was given (s)", {left + pw / 2 - 130, h - 5}, 0.45);
  const int threshold = result.base.localization.min_inliers;
  for (double t = 0; t < t_max_s; t += t_max_s / 60.0) {
    cv::line(panel, px(t, threshold), px(std::min(t + t_max_s / 120.0, t_max_s), threshold),
             {40, 40, 220}, 1);
  }
  int n = 0;
  for (const TrialRecord& r : result.trials) {
    if (r.mode != mode) continue;
    const auto& s = r.result.samples;
    const cv::Scalar colour =
        r.result.metrics.localized ? cv::Scalar(150, 110, 30) : cv::Scalar(60, 60, 200);
    for (std::size_t i = 1; i < s.size(); ++i) {
      cv::line(panel, px(s[i - 1].t_s, std::min(s[i - 1].inliers, max_inliers)),
               px(s[i].t_s, std::min(s[i].inliers, max_inliers)), colour, 1, cv::LINE_AA);
    }
    ++n;
  }
  put_text(panel, mode + " (" + std::to_string(n) + " trials; red: lost localization)", {left, 24},
           0.55, {20, 20, 20}, 1);
  return panel;
}

cv::Mat grid(const std::vector<cv::Mat>& panels, int columns, cv::Size cell) {
  const int rows = static_cast<int>((panels.size() + static_cast<std::size_t>(columns) - 1) /
                                    static_cast<std::size_t>(columns));
  cv::Mat out(rows * cell.height, columns * cell.width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < panels.size(); ++i) {
    cv::Mat scaled;
    const double k = std::min(cell.width / static_cast<double>(panels[i].cols),
                              cell.height / static_cast<double>(panels[i].rows));
    cv::resize(panels[i], scaled, cv::Size(), k, k, cv::INTER_AREA);
    const int c = static_cast<int>(i % static_cast<std::size_t>(columns));
    const int r = static_cast<int>(i / static_cast<std::size_t>(columns));
    scaled.copyTo(out(cv::Rect(c * cell.width, r * cell.height, scaled.cols, scaled.rows)));
  }
  return out;
}

}  // namespace

double surface_corner_strength(const core::sim::Texture& texture, double resolution_m,
                               double pixel_m, double noise_sigma,
                               const core::vision::TrackerConfig& tracker, int& selected) {
  // A 720 × 480 frame and the 16 px the detector may read beyond its edges.
  constexpr int kBorder = 16;
  const cv::Size frame(720, 480);
  const cv::Size padded(frame.width + 2 * kBorder, frame.height + 2 * kBorder);
  const double scale = pixel_m / resolution_m;  // floor texels per camera pixel
  const cv::Size texels(static_cast<int>(std::ceil(padded.width * scale)) + 2,
                        static_cast<int>(std::ceil(padded.height * scale)) + 2);
  selected = 0;
  auto patch = core::sim::draw_texture(texture, texels, resolution_m);
  if (!patch) {
    return 0.0;
  }
  cv::Mat view;
  cv::resize(*patch, view, padded, 0.0, 0.0, scale < 1.0 ? cv::INTER_LINEAR : cv::INTER_AREA);
  cv::Mat noisy(padded, CV_32F);
  cv::RNG rng(0x5eed);
  rng.fill(noisy, cv::RNG::NORMAL, 0.0, noise_sigma);
  cv::Mat grey;
  view.convertTo(grey, CV_32F);
  cv::Mat(grey + noisy).convertTo(grey, CV_8U);
  core::vision::CornerDetector detector;
  const core::vision::CornerParams params{.quality_level = tracker.quality_level,
                                          .min_eigen_floor = tracker.min_eigen_floor,
                                          .min_distance_px = tracker.min_distance_px};
  detector.allocate(frame, params, 0, tracker.max_features);
  detector.compute_strength(grey(cv::Rect(kBorder, kBorder, frame.width, frame.height)));
  std::vector<core::vision::Corner> corners(static_cast<std::size_t>(tracker.max_features));
  selected = detector.select({}, tracker.max_features, corners);
  if (selected == 0) {
    return 0.0;
  }
  std::vector<float> strengths;
  strengths.reserve(static_cast<std::size_t>(selected));
  for (int i = 0; i < selected; ++i) {
    strengths.push_back(corners[static_cast<std::size_t>(i)].strength);
  }
  std::nth_element(strengths.begin(), strengths.begin() + selected / 2, strengths.end());
  return static_cast<double>(strengths[static_cast<std::size_t>(selected / 2)]);
}

ExperimentCost experiment_cost(const ExperimentResult& result) {
  ExperimentCost cost;
  for (const TrialRecord& r : result.trials) {
    cost.frames += r.result.timing.frames;
    cost.render_ns += static_cast<double>(r.result.timing.render_ns);
    cost.track_ns += static_cast<double>(r.result.timing.track_ns);
    cost.trial_s += static_cast<double>(r.result.timing.total_ns) / 1e9;
    cost.sim_s += r.result.timing.sim_s;
  }
  return cost;
}

core::sim::FirmwareCounts wire_counts(const ExperimentResult& result) {
  core::sim::FirmwareCounts sum;
  for (const TrialRecord& r : result.trials) {
    sum += r.result.link;
  }
  return sum;
}

std::string wire_sentence(const core::sim::FirmwareCounts& c) {
  return "Every setpoint went through CRTP: encoded by the daemon's adapter "
         "(core/adapters/setpoint_packets) and decoded as the Crazyflie firmware reads it "
         "(core/sim/crazyflie_firmware) before it drove the vehicle: " +
         std::to_string(c.packets) + " packets (" + std::to_string(c.rpyt) + " legacy RPYT, " +
         std::to_string(c.velocity_world) + " velocity-world, " + std::to_string(c.stop) +
         " stop, " + std::to_string(c.external_pose) + " external pose; " +
         std::to_string(c.malformed + c.unsupported + c.other) + " not flown).";
}

std::vector<ModeSummary> summarize(const ExperimentResult& result) {
  std::vector<ModeSummary> out;
  for (const std::string& mode : result.modes) {
    ModeSummary s;
    s.mode = mode;
    std::vector<double> mins;
    for (const TrialRecord& r : result.trials) {
      if (r.mode != mode) continue;
      const auto& m = r.result.metrics;
      ++s.trials;
      s.reached += m.reached ? 1 : 0;
      s.localized += m.localized ? 1 : 0;
      s.reached_localized += m.reached && m.localized ? 1 : 0;
      mins.push_back(m.min_inliers);
      s.mean_time_s += m.time_s;
      s.mean_path_m += m.path_m;
      s.mean_stall_s += m.stall_s;
      s.mean_reversals += m.reversals;
    }
    if (s.trials > 0) {
      s.mean_time_s /= s.trials;
      s.mean_path_m /= s.trials;
      s.mean_stall_s /= s.trials;
      s.mean_reversals /= s.trials;
    }
    s.median_min_inliers = median(mins);
    out.push_back(s);
  }
  return out;
}

std::string trials_csv(const ExperimentResult& result) {
  std::ostringstream csv;
  csv << "mode,trial,seed,reached,localized,min_inliers,time_s,path_m,mean_inliers,lost_frames,"
         "stall_s,reversals,final_distance_m,start_dx_m,start_dy_m,start_dyaw_deg,end\n";
  for (const TrialRecord& r : result.trials) {
    const auto& m = r.result.metrics;
    csv << r.mode << ',' << r.trial << ',' << r.seed << ',' << (m.reached ? 1 : 0) << ','
        << (m.localized ? 1 : 0) << ',' << m.min_inliers << ',' << fixed(m.time_s, 3) << ','
        << fixed(m.path_m, 3) << ',' << fixed(m.mean_inliers, 1) << ',' << m.lost_frames << ','
        << fixed(m.stall_s, 2) << ',' << m.reversals << ',' << fixed(m.final_distance_m, 3) << ','
        << fixed(r.input.start_offset_m.x(), 4) << ',' << fixed(r.input.start_offset_m.y(), 4)
        << ',' << fixed(r.input.yaw_offset_rad * 180.0 / M_PI, 2) << ",\"" << m.end << "\"\n";
  }
  return csv.str();
}

// The data behind top_view.png and inliers.png: every sample of every trial (true position,
// inliers, |v̄| and λ), time from the goal command.
std::string samples_csv(const ExperimentResult& result) {
  std::ostringstream csv;
  csv << "mode,trial,t_s,x_m,y_m,z_m,inliers,vbar,lambda\n";
  for (const TrialRecord& r : result.trials) {
    for (const core::sim::TrialSample& s : r.result.samples) {
      csv << r.mode << ',' << r.trial << ',' << fixed(s.t_s, 3) << ',' << fixed(s.position_m.x(), 4)
          << ',' << fixed(s.position_m.y(), 4) << ',' << fixed(s.position_m.z(), 4) << ','
          << s.inliers << ',' << fixed(s.vbar, 4) << ',' << fixed(s.lambda, 4) << '\n';
    }
  }
  return csv.str();
}

std::string mode_table(const std::vector<ModeSummary>& summary) {
  std::ostringstream t;
  t << "| mode | trials | reached | localized | reached + localized | median min inliers | "
       "mean time (s) | mean path (m) | mean stall (s) | mean reversals |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ModeSummary& s : summary) {
    t << "| " << s.mode << " | " << s.trials << " | " << percent(s.reached, s.trials) << " | "
      << percent(s.localized, s.trials) << " | " << percent(s.reached_localized, s.trials) << " | "
      << fixed(s.median_min_inliers, 0) << " | " << fixed(s.mean_time_s, 1) << " | "
      << fixed(s.mean_path_m, 2) << " | " << fixed(s.mean_stall_s, 1) << " | "
      << fixed(s.mean_reversals, 1) << " |\n";
  }
  return t.str();
}

std::string summary_markdown(const ExperimentResult& result, const FloorMap& floor) {
  const core::sim::Arena& arena = result.arena->arena;
  const core::sim::TrialSetup& base = result.base;
  std::ostringstream md;
  md << "# fbpf experiment: " << arena.name << "\n\n"
     << "Arena file `" << result.arena->path.string() << "`: " << fixed(arena.size_m.x(), 1)
     << " m × " << fixed(arena.size_m.y(), 1) << " m, start (" << fixed(arena.start_m.x(), 2)
     << ", " << fixed(arena.start_m.y(), 2) << "), goal (" << fixed(arena.goal_m.x(), 2) << ", "
     << fixed(arena.goal_m.y(), 2) << "), goal radius " << fixed(arena.goal_radius_m, 2)
     << " m, camera height " << fixed(arena.flight_height_m, 2) << " m.\n\n";
  if (!arena.why.empty()) {
    md << "Why it is shaped so: " << arena.why << "\n\n";
  }
  md << "## Result per mode\n\n" << mode_table(summarize(result)) << "\n";
  md << "- **reached**: inside the goal radius within " << fixed(base.timeout_s, 0)
     << " s of navigation.\n"
     << "- **localized**: localization kept, judged as ORB-SLAM declares a loss: no run of "
     << base.localization.frames << " or more consecutive camera frames with fewer than "
     << base.localization.min_inliers << " inliers while navigating.\n"
     << "- **stall**: time with |v̄| < " << fixed(base.stall_vbar, 2)
     << "; **reversals**: sign changes of the commanded velocity along the goal direction "
        "(hysteresis ±"
     << fixed(base.reversal_speed_mps, 2) << " m/s).\n\n";
  md << "## The wire\n\n" << wire_sentence(wire_counts(result)) << "\n\n";
  md << "## Modes\n\n";
  for (const std::string& name : result.modes) {
    if (const world::Mode* m = world::find_mode(name)) {
      md << "- `" << m->name << "`: " << m->description << "\n";
    }
  }
  md << "\nParameters (the same on every arena): λ = " << fixed(base.field.lambda, 2)
     << ", θ̂_cs = " << fixed(base.field.theta_cs_hat_rad * 180.0 / M_PI, 0)
     << "°, r = " << fixed(base.field.r_px, 0) << " px, s = " << fixed(base.field.s_px, 0)
     << " px, p_c = p_o; tracker: " << base.tracker.max_features
     << " features, fresh set every frame (paper policy), absolute corner floor "
     << base.tracker.min_eigen_floor << "; cruise speed "
     << fixed(base.control.goal.cruise_speed_mps, 2) << " m/s; feature low-pass "
     << fixed(base.control.shaping.feature_cutoff_hz, 0) << " Hz.\n\n";

  md << "## Surfaces against the camera noise\n\n"
     << "What makes a floor plain is physical: the detail contrast a camera pixel sees (the "
        "floor's grey-level variation at the pixel's footprint, "
     << fixed(arena.flight_height_m / base.camera.fx_px * 1000.0, 1)
     << " mm at the image centre) against the sensor noise σ = "
     << fixed(base.photometric.noise_sigma, 1)
     << " grey levels re-drawn every frame. The corner strength is the median Shi-Tomasi strength "
        "of the "
     << base.tracker.max_features
     << " corners the tracker selects in a frame filled with the surface at that footprint (the "
        "noise included; "
        "the tracker's absolute floor is "
     << base.tracker.min_eigen_floor
     << "): the paper takes the globally strongest corners of each frame, so surfaces in view "
        "together compete by it (docs/experiment.md, finding 4).\n\n"
     << "| surface | kind | contrast (grey levels) | detail contrast | detail / noise | corner "
        "strength | corners selected |\n"
     << "|---|---|---|---|---|---|---|\n";
  const double pixel_m = arena.flight_height_m / base.camera.fx_px;
  const auto row = [&](const std::string& name, const core::sim::Texture& t) {
    auto patch = core::sim::draw_texture(t, cv::Size(400, 400), floor.resolution_m());
    const double detail =
        patch ? core::sim::detail_contrast(*patch, floor.resolution_m(), pixel_m) : 0.0;
    int selected = 0;
    const double strength = surface_corner_strength(
        t, floor.resolution_m(), pixel_m, base.photometric.noise_sigma, base.tracker, selected);
    md << "| " << name << " | " << core::sim::texture_kind_name(t.kind) << " | "
       << fixed(t.contrast, 1) << " | " << fixed(detail, 2) << " | "
       << fixed(base.photometric.noise_sigma > 0 ? detail / base.photometric.noise_sigma : 0.0, 2)
       << " | " << fixed(strength, 4) << " | " << selected << " |\n";
  };
  row("floor", arena.floor);
  for (const auto& region : arena.regions) {
    row(region.name, region.texture);
  }
  const ExperimentCost cost = experiment_cost(result);
  const double frames = cost.frames;
  md << "\n## Cost\n\n"
     << result.trials.size() << " trials, " << fixed(cost.sim_s, 0) << " s simulated in "
     << fixed(result.wall_s, 1) << " s wall on " << result.threads
     << " worker threads: " << fixed(cost.real_time_factor(result.wall_s), 1)
     << "× real time (the whole experiment, all workers); one trial on one thread runs "
     << fixed(cost.trial_real_time_factor(), 1)
     << "× real time (its thread time). Per camera frame: rendering "
     << fixed(frames > 0 ? cost.render_ns / frames / 1e6 : 0.0, 2) << " ms, tracking "
     << fixed(frames > 0 ? cost.track_ns / frames / 1e6 : 0.0, 2) << " ms (thread time, "
     << "shared 2-core machine).\n\n"
     << "Figures: `top_view.png` (every mode from above, trajectories coloured by inlier "
        "count), `top_<mode>.png`, `inliers.png` (inliers over time per mode); the data behind "
        "them, every sample of every trial, in `samples.csv`.\n";
  return md.str();
}

Expected<std::vector<std::filesystem::path>> write_report(const ExperimentResult& result,
                                                          const FloorMap& floor,
                                                          const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return make_error(dir.string() + ": cannot create directory: " + ec.message());
  }
  const auto write_text = [&](const std::filesystem::path& path,
                              const std::string& text) -> Expected<void> {
    std::ofstream out(path);
    out << text;
    if (!out) {
      return make_error(path.string() + ": cannot write");
    }
    return {};
  };
  if (auto ok = write_text(dir / "trials.csv", trials_csv(result)); !ok) {
    return Unexpected(ok.error());
  }
  if (auto ok = write_text(dir / "samples.csv", samples_csv(result)); !ok) {
    return Unexpected(ok.error());
  }
  if (auto ok = write_text(dir / "summary.md", summary_markdown(result, floor)); !ok) {
    return Unexpected(ok.error());
  }
  std::vector<std::filesystem::path> figures;
  const std::vector<ModeSummary> summary = summarize(result);
  std::vector<cv::Mat> tops;
  std::vector<cv::Mat> inliers;
  double t_max = 10.0;
  for (const TrialRecord& r : result.trials) {
    if (!r.result.samples.empty()) {
      t_max = std::max(t_max, r.result.samples.back().t_s);
    }
  }
  t_max = std::ceil(t_max / 5.0) * 5.0;
  const int max_inliers = std::max(100, result.base.tracker.max_features);
  for (const ModeSummary& s : summary) {
    cv::Mat top = mode_top_view(result, floor, s.mode, s);
    const auto path = dir / ("top_" + s.mode + ".png");
    if (!cv::imwrite(path.string(), top)) {
      return make_error(path.string() + ": cannot write");
    }
    figures.push_back(path);
    tops.push_back(top);
    inliers.push_back(inlier_panel(result, s.mode, t_max, max_inliers));
  }
  const int columns = tops.size() > 1 ? 2 : 1;
  const cv::Size cell(tops.front().cols / 2 + 10, tops.front().rows / 2 + 10);
  const auto top_path = dir / "top_view.png";
  const auto inlier_path = dir / "inliers.png";
  if (!cv::imwrite(top_path.string(), grid(tops, columns, cell)) ||
      !cv::imwrite(inlier_path.string(), grid(inliers, columns, {640, 300}))) {
    return make_error(dir.string() + ": cannot write the figures");
  }
  figures.insert(figures.begin(), {top_path, inlier_path});
  return figures;
}

cv::Mat path_top_view(const core::sim::Arena& arena, const FloorMap& floor,
                      const std::vector<Vec2>& path_m, const std::string& title,
                      const std::string& line) {
  TopView view = top_view(floor, kTopViewBorderM);
  const cv::Scalar path_colour(150, 110, 30);  // BGR: the inlier panel's "localized" blue
  for (std::size_t i = 1; i < path_m.size(); ++i) {
    cv::line(view.image, view.px(path_m[i - 1]), view.px(path_m[i]), path_colour, 3, cv::LINE_AA);
  }
  draw_start_goal(view, arena);
  return with_band(view.image, title, line, 0);
}

cv::Mat side_by_side(const cv::Mat& left, const cv::Mat& right) {
  const int height = std::max(left.rows, right.rows);
  const auto fit = [height](const cv::Mat& image) {
    cv::Mat out;
    const double k = static_cast<double>(height) / image.rows;
    cv::resize(image, out, cv::Size(), k, k, k < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
    return out;
  };
  const cv::Mat gap(height, 12, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat out;
  cv::hconcat(std::vector<cv::Mat>{fit(left), gap, fit(right)}, out);
  return out;
}

Expected<std::vector<std::filesystem::path>> write_trial_logs(const ExperimentResult& result,
                                                              const std::filesystem::path& dir) {
  using nlohmann::json;
  namespace topics = flightlog;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return make_error(dir.string() + ": " + ec.message());
  }
  std::vector<std::filesystem::path> paths;
  for (const TrialRecord& r : result.trials) {
    core::log::McapWriter w({.profile = "", .library = "fbpf experiment"});
    const auto channels = topics::add_flight_channels(w);
    const auto put = [&](topics::FlightTopic topic, double t_s, const json& message) {
      const auto t = static_cast<std::uint64_t>(std::llround(std::max(0.0, t_s) * 1e9));
      w.add_message(channels[topic], t, t, message.dump());
    };
    put(topics::kConfig, 0.0,
        {{"version", FBPF_VERSION},
         {"config_file", result.arena->arena.name + " (fbpf experiment, mode " + r.mode +
                             ", trial " + std::to_string(r.trial) + ", seed " +
                             std::to_string(r.seed) + ")"}});
    const auto& m = r.result.metrics;
    double last_s = 0.0;
    for (const core::sim::TrialSample& s : r.result.samples) {
      const auto t_ns = static_cast<std::int64_t>(std::llround(s.t_s * 1e9));
      put(topics::kControl, s.t_s,
          {{"t_ns", t_ns},
           {"state", "navigating"},
           {"position_m", {s.position_m.x(), s.position_m.y(), s.position_m.z()}},
           {"lambda", s.lambda}});
      put(topics::kVision, s.t_s, {{"t_ns", t_ns}, {"inliers", s.inliers}});
      last_s = s.t_s;
    }
    put(topics::kFlight, last_s,
        {{"t_ns", static_cast<std::int64_t>(std::llround(last_s * 1e9))},
         {"outcome", m.reached ? "goal" : "not reached"},
         {"reason", m.end},
         {"duration_s", m.time_s},
         {"navigations", 1},
         {"goals_reached", m.reached ? 1 : 0},
         {"failsafes_raised", m.localized ? json::array() : json::array({"vision_lost"})}});
    w.finish();
    const std::filesystem::path path = dir / (r.mode + "-" + std::to_string(r.trial) + ".mcap");
    std::ofstream out(path, std::ios::binary);
    const auto bytes = w.pending();
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      return make_error(path.string() + ": cannot write it");
    }
    paths.push_back(path);
  }
  return paths;
}

}  // namespace fbpf::tool
