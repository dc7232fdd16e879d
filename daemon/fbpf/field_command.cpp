// `fbpf field`: the paper's Fig. 3 for an image, and the field's numbers as JSON.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "core/common/units.hpp"
#include "core/fbpf/field_map.hpp"
#include "core/fbpf/potential_field.hpp"
#include "core/vision/tracker.hpp"
#include "daemon/common/camera_calibration.hpp"
#include "daemon/common/config.hpp"
#include "daemon/fbpf/commands.hpp"
#include "daemon/fbpf/demo_frame.hpp"
#include "daemon/fbpf/field_figure.hpp"
#include "drivers/platform/read_file.hpp"

namespace fbpf::tool {

namespace {

using core::pf::Feature;
using core::pf::Vec2;

struct FieldOptions {
  std::string image;
  bool synthetic = false;
  double goal_deg = 0.0;
  std::optional<double> lambda, theta_cs_deg, r_px, s_px, repulsive_weight;
  std::string pc;
  std::string features_csv;
  std::string config;
  std::string output;
  bool json = false;
  // The detector's knobs: absent, the configuration's [vision] (the flight tracker's).
  std::optional<int> max_features;
  std::optional<double> quality;
  int map_step_px = 30;
};

Expected<Vec2> parse_pc(const std::string& text) {
  double u = 0.0;
  double v = 0.0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf%c", &u, &v, &tail) != 2 || !std::isfinite(u) ||
      !std::isfinite(v)) {
    return make_error("--pc: expected U,V in pixels, got \"" + text + "\"");
  }
  return Vec2(u, v);
}

// One feature per line: `u,v` or `u,v,inlier` (inlier 0 or 1). Blank lines and lines starting
// with '#' are skipped, as is a first line of column names.
Expected<std::vector<Feature>> read_features_csv(const std::string& path) {
  const auto text = drivers::platform::read_file(path, config::kMaxTextFileBytes);
  if (!text) {
    return Unexpected(text.error());
  }
  std::istringstream file(*text);
  std::vector<Feature> features;
  std::string line;
  for (int number = 1; std::getline(file, line); ++number) {
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (line.empty() || line[0] == '#') {
      continue;
    }
    if (number == 1 && (line[0] == 'u' || line[0] == 'x')) {
      continue;  // header
    }
    double u = 0.0;
    double v = 0.0;
    int inlier = 1;
    char tail = 0;
    const int n = std::sscanf(line.c_str(), " %lf , %lf , %d %c", &u, &v, &inlier, &tail);
    if (n < 2 || n > 3 || (n == 3 && inlier != 0 && inlier != 1)) {
      return make_error(path + ":" + std::to_string(number) +
                        ": expected u,v or u,v,inlier (inlier 0 or 1), got \"" + line + "\"");
    }
    features.push_back({Vec2(u, v), inlier == 1});
  }
  return features;
}

// The features the vehicle would use: the flight tracker itself (its Shi-Tomasi with the
// absolute strength floor, its selection and spacing: core/vision/tracker.hpp) on this one
// frame, configured by [vision] and the camera model of the configuration (a pinhole of the
// image's size without one). Raw image pixels, as the figure draws the frame.
Expected<std::vector<Feature>> detect_features(const cv::Mat& grey, const FieldOptions& o,
                                               const config::Config& cfg) {
  core::vision::TrackerConfig tracker_config = cfg.vision.tracker;
  if (o.max_features) tracker_config.max_features = *o.max_features;
  if (o.quality) tracker_config.quality_level = *o.quality;
  auto camera = config::camera_model_from(cfg.vision, grey.cols, grey.rows);
  if (!camera) {
    return Unexpected(camera.error());
  }
  auto tracker = core::vision::Tracker::create(tracker_config, *camera);
  if (!tracker) {
    return Unexpected(tracker.error());
  }
  const core::vision::TrackResult& r = tracker->process(grey, 0);
  if (r.status != core::vision::FrameStatus::kOk) {
    return make_error("the image (" + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                      ") is not the size of the configuration's camera model");
  }
  std::vector<Feature> features;
  features.reserve(r.features.size());
  for (const core::vision::TrackedFeature& f : r.features) {
    features.push_back({Vec2(f.raw_px.x, f.raw_px.y), true});
  }
  return features;
}

nlohmann::json to_json(const Vec2& v) {
  return nlohmann::json::array({v.x(), v.y()});
}

int run_field(const FieldOptions& o) {
  config::Config cfg;
  if (!o.config.empty()) {
    auto loaded = config::load_config(o.config);
    if (!loaded) {
      std::cerr << "fbpf field: " << loaded.error().message << '\n';
      return 2;
    }
    cfg = *loaded;
  }
  core::pf::FieldParams params = cfg.fbpf;
  if (o.lambda) params.lambda = *o.lambda;
  if (o.theta_cs_deg) params.theta_cs_hat_rad = *o.theta_cs_deg * core::kDegToRad;
  if (o.r_px) params.r_px = *o.r_px;
  if (o.s_px) params.s_px = *o.s_px;
  if (o.repulsive_weight) params.repulsive_weight = *o.repulsive_weight;
  if (!o.pc.empty()) {
    auto pc = parse_pc(o.pc);
    if (!pc) {
      std::cerr << "fbpf field: " << pc.error().message << '\n';
      return 2;
    }
    params.pc_px = *pc;
  }
  auto field = core::pf::PotentialField::create(params);
  if (!field) {
    std::cerr << "fbpf field: " << field.error().message << '\n';
    return 2;
  }

  cv::Mat frame;
  if (o.synthetic) {
    frame = make_demo_floor_frame();
  } else if (!o.image.empty()) {
    frame = cv::imread(o.image, cv::IMREAD_GRAYSCALE);
    if (frame.empty()) {
      std::cerr << "fbpf field: " << o.image << ": cannot read image\n";
      return 2;
    }
  } else {
    std::cerr << "fbpf field: give an IMAGE or --synthetic\n";
    return 2;
  }

  std::vector<Feature> features;
  if (!o.features_csv.empty()) {
    auto read = read_features_csv(o.features_csv);
    if (!read) {
      std::cerr << "fbpf field: " << read.error().message << '\n';
      return 2;
    }
    features = std::move(*read);
  } else {
    auto detected = detect_features(frame, o, cfg);
    if (!detected) {
      std::cerr << "fbpf field: " << detected.error().message << '\n';
      return 1;
    }
    features = std::move(*detected);
  }

  // Without a calibration the optical centre is taken as the image centre.
  const Vec2 pc = params.pc_px.value_or(Vec2(frame.cols / 2.0, frame.rows / 2.0));
  const double goal_rad = o.goal_deg * core::kDegToRad;
  const Vec2 goal(std::cos(goal_rad), -std::sin(goal_rad));  // 0° = +u, 90° = image up

  if (o.json) {
    std::vector<core::pf::Charge> charges(features.size());
    const auto r = field->evaluate(features, goal, pc, charges);
    nlohmann::json out;
    out["pc"] = to_json(pc);
    out["goal_image"] = to_json(r.goal_image);
    out["theta_cs_rad"] = field->theta_cs();
    out["charges"] = nlohmann::json::array();
    for (std::size_t i = 0; i < r.charged; ++i) {
      const auto& c = charges[i];
      out["charges"].push_back({{"u", c.p_px.x()},
                                {"v", c.p_px.y()},
                                {"theta_rad", c.theta_rad},
                                {"q", c.q},
                                {"d_px", c.d_px},
                                {"f", to_json(c.f)}});
    }
    out["force"] = to_json(r.force);
    out["v_f"] = r.v_f ? to_json(*r.v_f) : nlohmann::json(nullptr);
    out["v"] = to_json(r.v);
    // Panel (c): the field over the grid of p_c, row-major, as the figure draws it.
    core::pf::FieldMap map;
    core::pf::compute_field_map(
        *field, features, goal,
        {.width_px = frame.cols, .height_px = frame.rows, .step_px = o.map_step_px}, map);
    nlohmann::json cells = nlohmann::json::array();
    for (const core::pf::FieldMapCell& cell : map.cells) {
      cells.push_back({{"pc", to_json(cell.pc_px)},
                       {"force", to_json(cell.force)},
                       {"v", to_json(cell.v)},
                       {"goal_friendly", cell.goal_friendly}});
    }
    out["field_map"] = {{"step_px", o.map_step_px},
                        {"columns", map.columns},
                        {"rows", map.rows},
                        {"cells", std::move(cells)}};
    std::cout << out.dump() << '\n';
  }
  if (!o.output.empty()) {
    const cv::Mat figure = render_field_figure({.frame = frame,
                                                .features = features,
                                                .field = &*field,
                                                .goal_image = goal,
                                                .pc_px = pc,
                                                .map_step_px = o.map_step_px});
    const std::filesystem::path out_path(o.output);
    if (out_path.has_parent_path()) {
      std::error_code ec;
      std::filesystem::create_directories(out_path.parent_path(), ec);
    }
    if (!cv::imwrite(o.output, figure)) {
      std::cerr << "fbpf field: " << o.output << ": cannot write image\n";
      return 1;
    }
    (o.json ? std::cerr : std::cout) << "figure: " << o.output << '\n';
  }
  return 0;
}

}  // namespace

void add_field_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<FieldOptions>();
  CLI::App* cmd = app.add_subcommand(
      "field",
      "Render the paper's Fig. 3 for an image: (a) frame and features, (b) charges at p_c, (c) the "
      "potential field map with goal-friendly (yellow) and feature-friendly (red) zones, (d) v_g, "
      "v_f and v at p_c. Image coordinates: u right, v down.");
  cmd->add_option("IMAGE", o->image, "Input image (any format OpenCV reads)")
      ->check(CLI::ExistingFile);
  cmd->add_flag(
      "--synthetic", o->synthetic,
      "Use a generated floor frame (carpet bottom-left, plain floor top-right) instead of IMAGE");
  cmd->add_option("--goal-deg", o->goal_deg,
                  "Goal direction in the image, degrees: 0 = right (+u), 90 = up (-v)")
      ->required();
  cmd->add_option("--config", o->config,
                  "Configuration file; its [fbpf] table sets the field's defaults, [vision] and "
                  "the camera model the detector's")
      ->check(CLI::ExistingFile);
  cmd->add_option("--lambda", o->lambda, "Blend weight of the goal, [0, 1] (default 0.45)");
  cmd->add_option("--theta-cs-deg", o->theta_cs_deg,
                  "Central angle of the neutral segment, (0, 360) degrees (default 30)");
  cmd->add_option("--r", o->r_px, "Dead-zone radius r, pixels (default 50)");
  cmd->add_option("--s", o->s_px, "Spread s, pixels (default 150)");
  cmd->add_option("--pc", o->pc, "Evaluation point p_c as U,V pixels (default: optical centre)");
  cmd->add_option("--repulsive", o->repulsive_weight,
                  "Charge outliers repulsively with weight W in (0, 1] (default 0: off)");
  cmd->add_option("--features", o->features_csv,
                  "Features from a CSV file, one u,v[,inlier] per line, instead of the flight "
                  "tracker's detector (Shi-Tomasi above [vision]'s relative and absolute floors)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--max-features", o->max_features,
                  "Detector: strongest N corners (default: [vision] max_features, 100)")
      ->check(CLI::Range(1, 2000));
  cmd->add_option("--quality", o->quality,
                  "Detector: relative quality level (default: [vision] quality_level, 0.01)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--map-step", o->map_step_px,
                  "Grid spacing of the field map, pixels (default 30)")
      ->check(CLI::Range(4, 200));
  cmd->add_flag("--json", o->json,
                "Print the field at p_c and the field map of panel (c) as one JSON object");
  cmd->add_option("-o,--output", o->output, "Write the figure to this PNG");
  cmd->callback([o, &exit_code] {
    if (o->image.empty() == !o->synthetic) {
      throw CLI::ValidationError("IMAGE", "give exactly one of IMAGE and --synthetic");
    }
    if (!o->json && o->output.empty()) {
      throw CLI::ValidationError("-o", "nothing to do: give -o OUT.png, --json, or both");
    }
    exit_code = run_field(*o);
  });
}

}  // namespace fbpf::tool
