#include "daemon/common/config.hpp"

#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "daemon/common/toml_reader.hpp"

namespace fbpf::config {

namespace {

// Marks a coefficient the file does not give.
constexpr double kNoValue = -1e300;

void read_fbpf(TableReader& t, core::pf::FieldParams& p) {
  using core::pf::kDegToRad;
  t.number("lambda", p.lambda, {.min = 0.0, .max = 1.0});
  double theta_cs_deg = p.theta_cs_hat_rad / kDegToRad;
  t.number("theta_cs_deg", theta_cs_deg,
           {.min = 0.0, .max = 360.0, .min_open = true, .max_open = true});
  p.theta_cs_hat_rad = theta_cs_deg * kDegToRad;
  t.number("r_px", p.r_px, {.min = 0.0});
  t.number("s_px", p.s_px, {.min = 0.0, .min_open = true});
  std::vector<double> pc;
  t.numbers("pc_px", pc, 2);
  if (pc.size() == 2) {
    p.pc_px = core::pf::Vec2(pc[0], pc[1]);
  }
  t.number("repulsive_weight", p.repulsive_weight, {.min = 0.0, .max = 1.0});
  t.check(core::pf::validate(p));
}

template <class Int>
void read_int(TableReader& t, std::string_view key, Int& out, std::int64_t min, std::int64_t max) {
  std::int64_t value = static_cast<std::int64_t>(out);
  t.integer(key, value, min, max);
  out = static_cast<Int>(value);
}

// An enumeration from its configuration name; `names[i]` names the value Enum(i).
template <class Enum>
void read_enum(TableReader& t, std::string_view key, Enum& out,
               const std::vector<std::string_view>& names) {
  std::string value(names[static_cast<std::size_t>(out)]);
  t.choice(key, value, names);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == value) out = static_cast<Enum>(i);
  }
}

// core/vision's errors start with the field's name, which the reader already prints.
Expected<void> without_field_prefix(const Expected<void>& validated) {
  if (validated) return validated;
  Error e = validated.error();
  const std::string prefix = e.field + ": ";
  if (e.message.starts_with(prefix)) e.message.erase(0, prefix.size());
  return Unexpected(std::move(e));
}

void read_vision(TableReader& t, VisionConfig& v) {
  using namespace core::vision;
  TrackerConfig& c = v.tracker;
  read_int(t, "max_features", c.max_features, 1, 2000);
  t.number("quality_level", c.quality_level, {.min = 0.0, .max = 1.0, .min_open = true});
  t.number("min_eigen_floor", c.min_eigen_floor, {.min = 0.0});
  t.number("min_distance_px", c.min_distance_px, {.min = 0.0, .max = 200.0});
  read_enum(t, "selection", c.selection, {"strongest", "grid"});
  read_int(t, "grid_cols", c.grid_cols, 1, 100);
  read_int(t, "grid_rows", c.grid_rows, 1, 100);
  read_enum(t, "policy", c.policy, {"paper", "refresh", "persistent"});
  read_int(t, "refresh_every_frames", c.refresh_every_frames, 1, 100000);
  read_int(t, "persistent_min_tracks", c.persistent_min_tracks, 0, 2000);
  read_int(t, "lk_window_px", c.lk_window_px, 5, 61);
  read_int(t, "lk_levels", c.lk_levels, 0, 6);
  read_int(t, "lk_max_iterations", c.lk_max_iterations, 1, 100);
  t.number("lk_epsilon_px", c.lk_epsilon_px, {.min = 0.0, .max = 10.0, .min_open = true});
  t.number("lk_min_eigen", c.lk_min_eigen, {.min = 0.0, .max = 1.0});
  t.number("fb_max_error_px", c.fb_max_error_px, {.min = 0.0, .max = 100.0});
  read_enum(t, "model", c.model, {"fundamental", "homography", "auto"});
  read_enum(t, "homography_solver", c.homography_solver, {"fbpf", "opencv_magsac"});
  t.number("homography_threshold_px", c.homography_threshold_px, {.min = 0.001, .max = 100.0});
  t.number("fundamental_threshold_px", c.fundamental_threshold_px, {.min = 0.001, .max = 100.0});
  t.number("ransac_confidence", c.ransac_confidence,
           {.min = 0.0, .max = 1.0, .min_open = true, .max_open = true});
  read_int(t, "ransac_max_iterations", c.ransac_max_iterations, 1, 100000);
  t.number("auto_homography_ratio", c.auto_homography_ratio, {.min = 0.0, .max = 1.0});
  read_int(t, "ransac_seed", c.ransac_seed, 0, std::numeric_limits<std::int64_t>::max());
  read_enum(t, "field", c.field, {"none", "even", "odd"});
  read_int(t, "lost_below_inliers", c.lost_below_inliers, 0, 2000);
  read_int(t, "lost_after_frames", c.lost_after_frames, 1, 1000);
  t.string("calibration", v.calibration_file);
  t.check(without_field_prefix(core::vision::validate(c)));
}

void read_camera_model(TableReader& t, VisionConfig& v) {
  using namespace core::vision;
  if (!t.present()) return;
  CameraParams p;
  read_enum(t, "model", p.lens, {"pinhole", "fisheye"});
  read_int(t, "width_px", p.width_px, 1, 16384);
  read_int(t, "height_px", p.height_px, 1, 16384);
  const Range positive{.min = 0.0, .min_open = true};
  t.number("fx_px", p.fx_px, positive);
  t.number("fy_px", p.fy_px, positive);
  t.number("cx_px", p.cx_px);
  t.number("cy_px", p.cy_px);
  // OpenCV's coefficient names; the count follows from the highest one given.
  const bool fisheye = p.lens == LensModel::kFisheyeKannalaBrandt;
  const std::vector<std::string_view> names =
      fisheye ? std::vector<std::string_view>{"k1", "k2", "k3", "k4"}
              : std::vector<std::string_view>{"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  int highest = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    double value = kNoValue;
    t.number(names[i], value);
    if (value != kNoValue) {
      p.distortion[i] = value;
      highest = static_cast<int>(i) + 1;
    }
  }
  if (fisheye) {
    p.distortion_count = highest > 0 ? 4 : 0;
  } else {
    p.distortion_count = highest == 0 ? 0 : highest <= 4 ? 4 : highest == 5 ? 5 : 8;
  }
  t.check(without_field_prefix(validate(p)));
  v.camera = p;
}

// The component tables, each read by its own function. A component adds its line here.
struct Component {
  std::string_view table;
  std::function<void(TableReader&, Config&)> read;
};

const std::vector<Component>& components() {
  static const std::vector<Component> list = {
      {"fbpf", [](TableReader& t, Config& c) { read_fbpf(t, c.fbpf); }},
      {"vision", [](TableReader& t, Config& c) { read_vision(t, c.vision); }},
      {"camera_model", [](TableReader& t, Config& c) { read_camera_model(t, c.vision); }},
  };
  return list;
}

}  // namespace

Expected<Config> parse_config(std::string_view text, std::string_view source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream message;
    message << source << ':' << e.source().begin.line << ':' << e.source().begin.column << ": "
            << e.description();
    return make_error(message.str());
  }
  Config config;
  for (const Component& component : components()) {
    const toml::node* node = root.get(component.table);
    if (node && !node->is_table()) {
      std::ostringstream message;
      message << source << ':' << node->source().begin.line << ": " << component.table
              << ": expected a table";
      return make_error(message.str(), std::string(component.table));
    }
    TableReader reader(node ? node->as_table() : nullptr, std::string(component.table),
                       std::string(source));
    component.read(reader, config);
    if (auto ok = reader.finish(); !ok) {
      return Unexpected(ok.error());
    }
  }
  for (const auto& [key, node] : root) {
    bool known = false;
    for (const Component& component : components()) {
      known = known || component.table == key.str();
    }
    if (!known) {
      std::ostringstream message;
      message << source << ':' << key.source().begin.line << ": " << key.str() << ": unknown table";
      return make_error(message.str(), std::string(key.str()));
    }
  }
  return config;
}

Expected<Config> load_config(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    return make_error(path.string() + ": cannot read configuration file");
  }
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) {
    return make_error(path.string() + ": error while reading configuration file");
  }
  return parse_config(text.str(), path.string());
}

}  // namespace fbpf::config
