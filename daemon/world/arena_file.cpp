#include "daemon/world/arena_file.hpp"

#include <algorithm>
#include <sstream>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <toml++/toml.h>

#include "core/common/units.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/toml_reader.hpp"
#include "drivers/platform/read_file.hpp"

namespace fbpf::world {

namespace {

using config::Range;
using config::TableReader;
using core::sim::Texture;
using core::sim::TextureKind;
using core::sim::Vec2;

using core::kDegToRad;
constexpr Range kGrey{.min = 0.0, .max = 255.0};
constexpr Range kCoordinate{.min = -100.0, .max = 100.0};

Vec2 vec2(const std::vector<double>& v, const Vec2& fallback) {
  return v.size() == 2 ? Vec2(v[0], v[1]) : fallback;
}

// The texture keys shared by [floor] and every region.
void read_texture(TableReader& t, Texture& texture, const std::filesystem::path& dir) {
  std::string kind = core::sim::texture_kind_name(texture.kind);
  t.choice("kind", kind,
           {"plain", "gravel", "carpet", "noise", "tiles", "speckle", "wood", "image"});
  if (!core::sim::parse_texture_kind(kind, texture.kind)) {
    t.fail("kind", "unknown texture kind");
  }
  t.number("mean", texture.mean, kGrey);
  t.number("contrast", texture.contrast, {.min = 0.0, .max = 128.0});
  t.number("scale_m", texture.scale_m, {.min = 0.0005, .max = 1.0});
  std::int64_t seed = texture.seed;
  t.integer("seed", seed, 0, 0xFFFFFFFF);
  texture.seed = static_cast<std::uint32_t>(seed);
  std::string image;
  t.string("image", image);
  if (texture.kind == TextureKind::kImage) {
    if (image.empty()) {
      t.fail("image", "kind = \"image\" needs image = \"FILE\"");
      return;
    }
    // The image lives beside the arena file: no absolute path, no climbing out with "..".
    const std::filesystem::path relative(image);
    const bool climbs = std::any_of(relative.begin(), relative.end(),
                                    [](const std::filesystem::path& part) { return part == ".."; });
    if (relative.has_root_path() || climbs) {
      t.fail("image", "\"" + image +
                          "\": must be a relative path inside the arena file's folder (no leading "
                          "/, no \"..\")");
      return;
    }
    const std::filesystem::path file = dir / relative;
    texture.image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    texture.image_path = file.string();
    if (texture.image.empty()) {
      t.fail("image", "cannot read image " + file.string());
    }
  } else if (!image.empty()) {
    t.fail("image", "image is only for kind = \"image\"");
  }
}

// A region's outline: rect_m = [x0, y0, x1, y1] or points_m = [x0, y0, x1, y1, x2, y2, ...].
void read_outline(TableReader& t, const toml::table& raw, std::vector<Vec2>& polygon) {
  std::vector<double> rect;
  t.numbers("rect_m", rect, 4, kCoordinate);
  std::vector<double> points;
  const toml::array* array = raw.get_as<toml::array>("points_m");
  t.numbers("points_m", points, array ? array->size() : 0, kCoordinate);
  if (!rect.empty() && !points.empty()) {
    t.fail("points_m", "give rect_m or points_m, not both");
    return;
  }
  if (rect.size() == 4) {
    const double x0 = std::min(rect[0], rect[2]);
    const double x1 = std::max(rect[0], rect[2]);
    const double y0 = std::min(rect[1], rect[3]);
    const double y1 = std::max(rect[1], rect[3]);
    polygon = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    return;
  }
  if (points.size() < 6 || points.size() % 2 != 0) {
    t.fail(points.empty() ? "rect_m" : "points_m",
           "a region needs rect_m = [x0, y0, x1, y1] or points_m with at least 3 x, y pairs");
    return;
  }
  for (std::size_t i = 0; i + 1 < points.size(); i += 2) {
    polygon.emplace_back(points[i], points[i + 1]);
  }
}

std::string where(const std::filesystem::path& path, const toml::source_region& source) {
  std::ostringstream text;
  text << path.string() << ':' << source.begin.line << ':' << source.begin.column;
  return text.str();
}

}  // namespace

Expected<ArenaFile> parse_arena(const std::string& text, const std::filesystem::path& path) {
  toml::table root;
  try {
    root = toml::parse(text, path.string());
  } catch (const toml::parse_error& e) {
    return make_error(where(path, e.source()) + ": " + std::string(e.description()));
  }
  const std::string file = path.string();
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  ArenaFile out;
  out.path = path;
  core::sim::Arena& a = out.arena;
  a.name = path.stem().string();
  TableReader top(&root, "arena", file);
  top.string("name", a.name);
  top.string("why", a.why);
  std::vector<double> v;
  top.numbers("size_m", v, 2, {.min = 0.5, .max = 50.0});
  a.size_m = vec2(v, a.size_m);
  v.clear();
  top.numbers("start_m", v, 2, kCoordinate);
  a.start_m = vec2(v, a.start_m);
  v.clear();
  top.numbers("goal_m", v, 2, kCoordinate);
  a.goal_m = vec2(v, a.goal_m);
  top.number("goal_radius_m", a.goal_radius_m, {.min = 0.02, .max = 2.0});
  top.number("flight_height_m", a.flight_height_m, {.min = 0.15, .max = 3.0});
  double yaw_deg = a.start_yaw_rad / kDegToRad;
  top.number("start_yaw_deg", yaw_deg, {.min = -180.0, .max = 180.0});
  a.start_yaw_rad = yaw_deg * kDegToRad;

  {
    TableReader floor = top.table("floor");
    a.floor = {.kind = TextureKind::kPlain, .mean = 128.0, .contrast = 1.5, .scale_m = 0.05};
    read_texture(floor, a.floor, dir);
    if (auto ok = floor.finish(); !ok) {
      return Unexpected(ok.error());
    }
  }
  {
    TableReader camera = top.table("camera");
    core::sim::PhotometricOptions& p = out.photometric;
    camera.number("noise_sigma", p.noise_sigma, {.min = 0.0, .max = 40.0});
    camera.number("gain", p.gain, {.min = 0.0, .max = 4.0, .min_open = true});
    camera.number("vignetting", p.vignetting, {.min = 0.0, .max = 1.0, .max_open = true});
    camera.number("blur_sigma_px", p.blur_sigma_px, {.min = 0.0, .max = 10.0});
    bool interlaced = p.field == core::vision::Field::kInterlaced;
    camera.boolean("interlaced", interlaced);
    p.field = interlaced ? core::vision::Field::kInterlaced : core::vision::Field::kProgressive;
    if (auto ok = camera.finish(); !ok) {
      return Unexpected(ok.error());
    }
  }
  {
    // [region.NAME] tables, painted in file order (later ones over earlier ones).
    TableReader regions = top.table("region");
    const toml::table* raw = root.get_as<toml::table>("region");
    std::vector<std::pair<int, std::string>> order;
    if (raw) {
      for (const auto& [key, node] : *raw) {
        order.emplace_back(static_cast<int>(node.source().begin.line), std::string(key.str()));
      }
    }
    std::sort(order.begin(), order.end());
    for (const auto& [line, name] : order) {
      TableReader r = regions.table(name);
      const toml::table* raw_region = raw->get_as<toml::table>(name);
      if (!raw_region) {
        return make_error(file + ":" + std::to_string(line) + ": region." + name +
                          ": expected a table");
      }
      core::sim::Region region;
      region.name = name;
      region.texture = {.kind = TextureKind::kGravel, .contrast = 40.0, .scale_m = 0.012};
      read_outline(r, *raw_region, region.polygon_m);
      read_texture(r, region.texture, dir);
      if (auto ok = r.finish(); !ok) {
        return Unexpected(ok.error());
      }
      a.regions.push_back(std::move(region));
    }
    if (auto ok = regions.finish(); !ok) {
      return Unexpected(ok.error());
    }
  }
  if (auto ok = top.finish(); !ok) {
    return Unexpected(ok.error());
  }
  const auto inside = [&](const Vec2& p) {
    return p.x() >= 0.0 && p.y() >= 0.0 && p.x() <= a.size_m.x() && p.y() <= a.size_m.y();
  };
  if (!inside(a.start_m) || !inside(a.goal_m)) {
    return make_error(file + ": arena: start_m and goal_m must lie inside the arena", "start_m");
  }
  return out;
}

Expected<ArenaFile> load_arena(const std::filesystem::path& path) {
  auto text = drivers::platform::read_file(path, config::kMaxTextFileBytes);
  if (!text) {
    return Unexpected(text.error());
  }
  return parse_arena(*text, path);
}

}  // namespace fbpf::world
