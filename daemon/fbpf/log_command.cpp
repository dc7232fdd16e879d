// `fbpf log`: reads fbpfd's flight logs (docs/flight-log.md) with the project's MCAP reader
// (core/log/mcap_reader.hpp): `info` (duration, topics, counts, outcome), `export` (one CSV a
// topic), `plot` (inliers, velocity, λ over time; the flown path over an arena), with the look
// of `fbpf experiment`'s figures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/log/mcap_reader.hpp"
#include "daemon/common/config.hpp"
#include "daemon/fbpf/commands.hpp"
#include "daemon/fbpf/experiment_report.hpp"
#include "daemon/world/arena_file.hpp"

namespace fbpf::tool {

namespace {

namespace fs = std::filesystem;
// Fields in the order the file holds them (the daemon writes t_ns first).
using json = nlohmann::ordered_json;

// A flight log is a few MB a minute; this bounds what `fbpf log` reads into memory.
constexpr std::uintmax_t kMaxLogBytes = std::uintmax_t{4} << 30;

struct LogCli {
  std::string file;
  bool json_out = false;
  std::string csv_dir;
  std::string out_dir;
  std::string arena;
};

// One topic's messages, parsed, in log-time order.
struct Topic {
  std::string name;
  std::string encoding;
  std::vector<std::uint64_t> log_time_ns;
  std::vector<json> messages;
};

struct Log {
  core::log::McapFile file;
  std::map<std::string, Topic> topics;
  std::uint64_t start_ns = 0, end_ns = 0;
  std::size_t unparsed = 0;  // messages that are not JSON
  [[nodiscard]] const Topic* topic(const std::string& name) const {
    const auto it = topics.find(name);
    return it == topics.end() ? nullptr : &it->second;
  }
};

Expected<Log> read_log(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) {
    return make_error(path + ": " + ec.message());
  }
  if (size > kMaxLogBytes) {
    return make_error(path + ": " + std::to_string(size) + " bytes is more than fbpf log reads");
  }
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size))) {
    return make_error(path + ": cannot read it");
  }
  auto file = core::log::read_mcap(bytes);
  if (!file) {
    return make_error(path + ": " + file.error().message);
  }
  Log log;
  log.file = std::move(*file);
  bool first = true;
  for (const core::log::McapMessage& m : log.file.messages) {
    const core::log::McapChannel* c = log.file.channel(m.channel_id);
    Topic& t = log.topics[c->topic];
    t.name = c->topic;
    t.encoding = c->message_encoding;
    log.start_ns = first ? m.log_time_ns : std::min(log.start_ns, m.log_time_ns);
    log.end_ns = first ? m.log_time_ns : std::max(log.end_ns, m.log_time_ns);
    first = false;
    json j = c->message_encoding == "json" ? json::parse(m.data, nullptr, false) : json();
    if (j.is_discarded() || !j.is_object()) {
      ++log.unparsed;
      continue;
    }
    t.log_time_ns.push_back(m.log_time_ns);
    t.messages.push_back(std::move(j));
  }
  for (const core::log::McapChannel& c : log.file.channels) {
    log.topics[c.topic].name = c.topic;  // topics without messages are listed too
    log.topics[c.topic].encoding = c.message_encoding;
  }
  return log;
}

json info_object(const std::string& path, const Log& log) {
  json topics = json::object();
  for (const auto& [name, t] : log.topics) {
    topics[name] = t.messages.size();
  }
  json o = {{"file", path},
            {"library", log.file.library},
            {"complete", log.file.complete},
            {"end_note", log.file.complete ? json(nullptr) : json(log.file.end_note)},
            {"chunks", log.file.chunks},
            {"messages", log.file.messages.size()},
            {"unparsed", log.unparsed},
            {"duration_s", static_cast<double>(log.end_ns - log.start_ns) / 1e9},
            {"topics", topics}};
  const Topic* flight = log.topic("/flight");
  if (flight != nullptr && !flight->messages.empty()) {
    o["outcome"] = flight->messages.back();
  } else {
    o["outcome"] = nullptr;  // cut short: the file ends before the daemon closed the flight
  }
  const Topic* events = log.topic("/event");
  json states = json::array();
  if (events != nullptr) {
    for (const json& e : events->messages) {
      if (e.value("kind", "") == "state_changed") states.push_back(e.value("to", ""));
    }
  }
  o["states"] = states;
  return o;
}

int run_info(const LogCli& cli) {
  auto log = read_log(cli.file);
  if (!log) {
    std::cerr << "fbpf log info: " << log.error().message << '\n';
    return 1;
  }
  const json o = info_object(cli.file, *log);
  if (cli.json_out) {
    std::cout << o.dump(2) << '\n';
    return 0;
  }
  std::printf("file:     %s\n", cli.file.c_str());
  std::printf("written:  %s\n", log->file.library.c_str());
  std::printf("state:    %s\n",
              log->file.complete ? "complete" : ("cut short: " + log->file.end_note).c_str());
  std::printf("duration: %.1f s, %zu messages in %llu chunks\n", o["duration_s"].get<double>(),
              log->file.messages.size(), static_cast<unsigned long long>(log->file.chunks));
  std::printf("topics:\n");
  for (const auto& [name, t] : log->topics) {
    std::printf("  %-10s %8zu\n", name.c_str(), t.messages.size());
  }
  std::string path_of_states;
  for (const json& s : o["states"]) {
    path_of_states += (path_of_states.empty() ? "" : " > ") + s.get<std::string>();
  }
  std::printf("states:   %s\n", path_of_states.empty() ? "-" : path_of_states.c_str());
  if (o["outcome"].is_object()) {
    const json& f = o["outcome"];
    std::printf("outcome:  %s (%s); %d navigation(s), %d goal(s) reached; failsafes raised: %s\n",
                f.value("outcome", "?").c_str(), f.value("reason", "?").c_str(),
                f.value("navigations", 0), f.value("goals_reached", 0),
                f.contains("failsafes_raised") && !f["failsafes_raised"].empty()
                    ? f["failsafes_raised"].dump().c_str()
                    : "none");
  } else {
    std::printf("outcome:  unknown (the file ends before the flight was closed)\n");
  }
  return 0;
}

// ---- export ------------------------------------------------------------------------------------

std::string csv_field(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (const char c : s) {
      q += c == '"' ? std::string("\"\"") : std::string(1, c);
    }
    return q + "\"";
  }
  if (v.is_object() || v.is_array()) return csv_field(json(v.dump()));
  return v.dump();
}

// Columns: log time, then each field in order of first appearance; a numeric array of n becomes
// n columns NAME_0..NAME_{n-1}.
std::string topic_csv(const Topic& t) {
  std::vector<std::string> fields;
  std::map<std::string, std::size_t> widths;  // 0: a scalar column
  for (const json& m : t.messages) {
    for (const auto& [k, v] : m.items()) {
      const bool numbers = v.is_array() && !v.empty() &&
                           std::all_of(v.begin(), v.end(),
                                       [](const json& x) { return x.is_number() || x.is_null(); });
      if (!widths.contains(k)) {
        fields.push_back(k);
        widths[k] = 0;
      }
      if (numbers) widths[k] = std::max(widths[k], v.size());
    }
  }
  std::string out = "log_time_ns";
  for (const std::string& f : fields) {
    if (widths[f] == 0) {
      out += "," + f;
    } else {
      for (std::size_t i = 0; i < widths[f]; ++i)
        out += "," + f + "_" + std::to_string(i);
    }
  }
  out += "\n";
  for (std::size_t r = 0; r < t.messages.size(); ++r) {
    const json& m = t.messages[r];
    out += std::to_string(t.log_time_ns[r]);
    for (const std::string& f : fields) {
      const json v = m.contains(f) ? m[f] : json();
      if (widths[f] == 0) {
        out += "," + csv_field(v);
      } else {
        for (std::size_t i = 0; i < widths[f]; ++i) {
          out += "," + (v.is_array() && i < v.size() ? csv_field(v[i]) : std::string());
        }
      }
    }
    out += "\n";
  }
  return out;
}

std::string file_stem(const std::string& topic) {
  std::string s = topic;
  while (!s.empty() && s.front() == '/')
    s.erase(0, 1);
  std::replace_if(
      s.begin(), s.end(), [](char c) { return c == '/' || c == ' '; }, '_');
  return s.empty() ? "topic" : s;
}

Expected<void> make_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    return make_error(dir + ": cannot create the directory" + (ec ? ": " + ec.message() : ""));
  }
  return {};
}

int run_export(const LogCli& cli) {
  auto log = read_log(cli.file);
  if (!log) {
    std::cerr << "fbpf log export: " << log.error().message << '\n';
    return 1;
  }
  if (auto ok = make_dir(cli.csv_dir); !ok) {
    std::cerr << "fbpf log export: " << ok.error().message << '\n';
    return 1;
  }
  for (const auto& [name, t] : log->topics) {
    const fs::path path = fs::path(cli.csv_dir) / (file_stem(name) + ".csv");
    std::ofstream out(path);
    out << topic_csv(t);
    if (!out) {
      std::cerr << "fbpf log export: " << path.string() << ": cannot write it\n";
      return 1;
    }
    std::printf("%s: %zu rows\n", path.c_str(), t.messages.size());
  }
  return 0;
}

// ---- plot --------------------------------------------------------------------------------------

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale,
              const cv::Scalar& colour = {20, 20, 20}, int thickness = 1) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

struct Series {
  std::string label;
  cv::Scalar colour;  // BGR
  std::vector<double> t_s, v;
};

// A time-series panel in the look of the experiment's inlier panel: white, a grey frame, light
// grid lines, the title above, the time axis below; a dashed red line at `dashed` when given.
cv::Mat time_panel(const std::string& title, const std::string& y_label,
                   const std::vector<Series>& series, std::optional<double> dashed = {}) {
  const int w = 900, h = 320, left = 70, right = 15, top = 35, bottom = 40;
  cv::Mat panel(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double t_max = 1.0, lo = 0.0, hi = 1.0;
  bool any = false;
  for (const Series& s : series) {
    for (std::size_t i = 0; i < s.v.size(); ++i) {
      if (!std::isfinite(s.v[i])) continue;
      lo = any ? std::min(lo, s.v[i]) : std::min(0.0, s.v[i]);
      hi = any ? std::max(hi, s.v[i]) : std::max(s.v[i], lo + 1e-6);
      t_max = std::max(t_max, s.t_s[i]);
      any = true;
    }
  }
  if (dashed) hi = std::max(hi, *dashed);
  const double pad = 0.05 * (hi - lo);
  lo -= lo < 0.0 ? pad : 0.0;
  hi += pad;
  const int pw = w - left - right, ph = h - top - bottom;
  const auto px = [&](double t_s, double v) {
    return cv::Point(left + static_cast<int>(std::lround(pw * t_s / t_max)),
                     top + ph - static_cast<int>(std::lround(ph * (v - lo) / (hi - lo))));
  };
  cv::rectangle(panel, {left, top}, {left + pw, top + ph}, {120, 120, 120});
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4.0;
    cv::line(panel, px(0, v), px(t_max, v), {235, 235, 235});
    char text[32];
    std::snprintf(text, sizeof text, "%.2f", v);
    put_text(panel, text, px(0, v) + cv::Point(-60, 5), 0.4);
  }
  const double tick = t_max > 120 ? 30.0 : t_max > 40 ? 10.0 : t_max > 10 ? 5.0 : 1.0;
  for (double t = 0; t <= t_max + 1e-9; t += tick) {
    put_text(panel, std::to_string(static_cast<int>(t)), px(t, lo) + cv::Point(-6, 18), 0.4);
  }
  put_text(panel, "time since the flight's start (s)", {left + pw / 2 - 130, h - 5}, 0.45);
  if (dashed) {
    for (double t = 0; t < t_max; t += t_max / 60.0) {
      cv::line(panel, px(t, *dashed), px(std::min(t + t_max / 120.0, t_max), *dashed),
               {40, 40, 220}, 1);
    }
  }
  int legend_x = left + pw - 10;
  for (auto it = series.rbegin(); it != series.rend(); ++it) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(it->label, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
    legend_x -= 24 + size.width + 16;
    cv::line(panel, {legend_x, 20}, {legend_x + 20, 20}, it->colour, 2, cv::LINE_AA);
    put_text(panel, it->label, {legend_x + 24, 25}, 0.45);
  }
  for (const Series& s : series) {
    for (std::size_t i = 1; i < s.v.size(); ++i) {
      if (!std::isfinite(s.v[i - 1]) || !std::isfinite(s.v[i])) continue;
      cv::line(panel, px(s.t_s[i - 1], s.v[i - 1]), px(s.t_s[i], s.v[i]), s.colour, 1, cv::LINE_AA);
    }
  }
  put_text(panel, title + " (" + y_label + ")", {left, 24}, 0.55, {20, 20, 20}, 1);
  return panel;
}

double number(const json& v) {
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

Series field(const Log& log, const std::string& topic, const std::string& key, int index,
             const std::string& label, cv::Scalar colour) {
  Series s{label, colour, {}, {}};
  if (const Topic* t = log.topic(topic)) {
    for (std::size_t i = 0; i < t->messages.size(); ++i) {
      const json& m = t->messages[i];
      if (!m.contains(key)) continue;
      const json& v = m[key];
      s.t_s.push_back(static_cast<double>(t->log_time_ns[i] - log.start_ns) / 1e9);
      s.v.push_back(index < 0 ? number(v)
                              : (v.is_array() && static_cast<std::size_t>(index) < v.size()
                                     ? number(v[static_cast<std::size_t>(index)])
                                     : std::numeric_limits<double>::quiet_NaN()));
    }
  }
  return s;
}

// The loss threshold of the configuration in the file, or the default rule's.
int min_inliers(const Log& log) {
  config::Config c;
  if (const Topic* t = log.topic("/config"); t != nullptr && !t->messages.empty()) {
    const std::string toml = t->messages[0].value("config_toml", "");
    if (!toml.empty()) {
      if (auto parsed = config::parse_config(toml, "the log's /config"); parsed) c = *parsed;
    }
  }
  return c.localization.min_inliers;
}

int run_plot(const LogCli& cli) {
  auto log = read_log(cli.file);
  if (!log) {
    std::cerr << "fbpf log plot: " << log.error().message << '\n';
    return 1;
  }
  if (auto ok = make_dir(cli.out_dir); !ok) {
    std::cerr << "fbpf log plot: " << ok.error().message << '\n';
    return 1;
  }
  const cv::Scalar blue(150, 110, 30), orange(30, 120, 230), green(60, 160, 60);
  struct Figure {
    std::string name;
    cv::Mat image;
  };
  std::vector<Figure> figures;
  figures.push_back(
      {"inliers.png",
       time_panel("inliers over time; red: the loss threshold", "inliers",
                  {field(*log, "/vision", "inliers", -1, "inliers", blue)}, min_inliers(*log))});
  cv::Mat velocity;
  cv::vconcat(time_panel("velocity x: commanded and actual", "m/s",
                         {field(*log, "/control", "velocity_sp_mps", 0, "commanded", orange),
                          field(*log, "/control", "velocity_mps", 0, "actual", blue)}),
              time_panel("velocity y: commanded and actual", "m/s",
                         {field(*log, "/control", "velocity_sp_mps", 1, "commanded", orange),
                          field(*log, "/control", "velocity_mps", 1, "actual", blue)}),
              velocity);
  figures.push_back({"velocity.png", velocity});
  figures.push_back(
      {"lambda.png", time_panel("lambda (the field's weight) over time", "lambda",
                                {field(*log, "/control", "lambda", -1, "lambda", green)})});
  if (!cli.arena.empty()) {
    auto arena = world::load_arena(resolve(cli.arena));
    if (!arena) {
      std::cerr << "fbpf log plot: " << arena.error().message << '\n';
      return 1;
    }
    auto floor = core::sim::FloorMap::build(arena->arena);
    if (!floor) {
      std::cerr << "fbpf log plot: " << floor.error().message << '\n';
      return 1;
    }
    std::vector<core::sim::Vec2> path;
    if (const Topic* t = log->topic("/control")) {
      for (const json& m : t->messages) {
        const json& p = m["position_m"];
        if (m.value("state", "") != "idle" && p.is_array() && p.size() == 3 && p[0].is_number()) {
          path.emplace_back(p[0].get<double>(), p[1].get<double>());
        }
      }
    }
    figures.push_back({"top_view.png",
                       path_top_view(arena->arena, *floor, path, arena->arena.name + ": the flight",
                                     fs::path(cli.file).filename().string())});
  }
  for (const Figure& f : figures) {
    const fs::path path = fs::path(cli.out_dir) / f.name;
    if (!cv::imwrite(path.string(), f.image)) {
      std::cerr << "fbpf log plot: " << path.string() << ": cannot write it\n";
      return 1;
    }
    std::printf("%s\n", path.c_str());
  }
  return 0;
}

}  // namespace

void add_log_command(CLI::App& app, int& exit_code) {
  auto cli = std::make_shared<LogCli>();
  CLI::App* log = app.add_subcommand(
      "log", "Read fbpfd's flight logs (MCAP; docs/flight-log.md): info, export, plot");
  log->require_subcommand(1);
  CLI::App* info = log->add_subcommand(
      "info", "Duration, topics and their message counts, the states flown and the outcome");
  info->add_option("FILE", cli->file, "A flight log (.mcap)")->required()->check(CLI::ExistingFile);
  info->add_flag("--json", cli->json_out, "Print one JSON object instead of the text");
  info->callback([cli, &exit_code] { exit_code = run_info(*cli); });
  CLI::App* exp = log->add_subcommand(
      "export", "One CSV a topic (log time, then each field; arrays as NAME_0, NAME_1, ...)");
  exp->add_option("FILE", cli->file, "A flight log (.mcap)")->required()->check(CLI::ExistingFile);
  exp->add_option("--csv", cli->csv_dir, "The directory for the CSV files (created)")->required();
  exp->callback([cli, &exit_code] { exit_code = run_export(*cli); });
  CLI::App* plot = log->add_subcommand(
      "plot",
      "Figures: inliers, commanded and actual velocity, lambda over time; with --arena "
      "the flown path over the arena from above");
  plot->add_option("FILE", cli->file, "A flight log (.mcap)")->required()->check(CLI::ExistingFile);
  plot->add_option("-o,--out", cli->out_dir, "The directory for the PNG files (created)")
      ->required();
  plot->add_option("--arena", cli->arena,
                   "An arena file (config/arenas/*.toml) to draw the path on");
  plot->callback([cli, &exit_code] { exit_code = run_plot(*cli); });
}

}  // namespace fbpf::tool
