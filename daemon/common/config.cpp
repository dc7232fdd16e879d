#include "daemon/common/config.hpp"

#include <fstream>
#include <functional>
#include <sstream>
#include <utility>
#include <vector>

#include "daemon/common/toml_reader.hpp"

namespace fbpf::config {

namespace {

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

void read_camera(TableReader& t, drivers::camera::Options& o) {
  namespace cam = drivers::camera;
  t.string("uri", o.uri);
  if (auto uri = cam::parse_uri(o.uri); !uri) t.fail("uri", uri.error().message);
  std::int64_t v = o.width_px;
  t.integer("width_px", v, 16, 4096);
  o.width_px = static_cast<int>(v);
  v = o.height_px;
  t.integer("height_px", v, 16, 4096);
  o.height_px = static_cast<int>(v);
  std::string text = cam::to_string(o.format);
  t.choice("format", text, {"auto", "yuyv", "grey", "mjpeg"});
  if (auto f = cam::parse_format_choice(text)) o.format = *f;
  text = cam::to_string(o.field);
  t.choice("field", text, {"frame", "top", "bottom", "alternate"});
  if (auto f = cam::parse_field_mode(text)) o.field = *f;
  v = o.input;
  t.integer("input", v, -1, 255);
  o.input = static_cast<int>(v);
  text = cam::to_string(o.standard);
  t.choice("standard", text, {"none", "ntsc", "pal"});
  if (auto s = cam::parse_standard(text)) o.standard = *s;
  v = o.buffers;
  t.integer("buffers", v, 2, 32);
  o.buffers = static_cast<int>(v);
  v = o.pool_slots;
  t.integer("pool_slots", v, 2, 64);
  o.pool_slots = static_cast<int>(v);
  t.integer("reopen_min_ms", o.reopen_min_ms, 1, 600000);
  t.integer("reopen_max_ms", o.reopen_max_ms, 1, 600000);
  t.number("rate_hz", o.rate_hz, {.max = 1000.0});
  t.boolean("loop", o.loop);
  t.integer("timeout_ms", o.timeout_ms, 1, 60000);
  t.check(cam::validate(o));
}

// The component tables, each read by its own function. A component adds its line here.
struct Component {
  std::string_view table;
  std::function<void(TableReader&, Config&)> read;
};

const std::vector<Component>& components() {
  static const std::vector<Component> list = {
      {"fbpf", [](TableReader& t, Config& c) { read_fbpf(t, c.fbpf); }},
      {"camera", [](TableReader& t, Config& c) { read_camera(t, c.camera); }},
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
