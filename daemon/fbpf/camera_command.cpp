// `fbpf camera probe URI` and `fbpf camera record URI --frames N --out DIR`.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "core/common/units.hpp"
#include "daemon/common/config.hpp"
#include "daemon/fbpf/commands.hpp"
#include "drivers/camera/open_camera.hpp"
#include "drivers/camera/v4l2_probe.hpp"

namespace fbpf::tool {

namespace {

namespace cam = drivers::camera;

struct CameraOptions {
  std::string uri;
  std::string config;
  bool json = false;
  int frames = 100;
  std::string out;
  int max_timeouts = 10;
};

Expected<cam::Options> base_options(const CameraOptions& o) {
  if (o.config.empty()) return cam::Options{};
  auto loaded = config::load_config(o.config);
  if (!loaded) return Unexpected(loaded.error());
  return loaded->camera;
}

nlohmann::json stats_json(const cam::Stats& s) {
  return {{"frames", s.frames},
          {"drops", s.drops},
          {"superseded", s.superseded},
          {"error_frames", s.error_frames},
          {"bad_frames", s.bad_frames},
          {"timeouts", s.timeouts},
          {"interrupted", s.interrupted},
          {"pool_exhausted", s.pool_exhausted},
          {"device_lost", s.device_lost},
          {"reopened", s.reopened},
          {"timestamp_errors", s.timestamp_errors}};
}

nlohmann::json format_json(const cam::Format& f) {
  return {{"width_px", f.width_px},
          {"height_px", f.height_px},
          {"stride_bytes", f.stride_bytes},
          {"source_format", cam::to_string(f.source_format)},
          {"source_width_px", f.source_width_px},
          {"source_height_px", f.source_height_px},
          {"source_stride_bytes", f.source_stride_bytes},
          {"source_size_bytes", f.source_size_bytes},
          {"source_field", cam::to_string(f.source_field)},
          {"rate_hz", f.rate_hz},
          {"description", f.description}};
}

nlohmann::json probe_json(const cam::V4l2Probe& p) {
  nlohmann::json j = {{"driver", p.driver},
                      {"card", p.card},
                      {"bus_info", p.bus_info},
                      {"capabilities", p.capability_names},
                      {"current_input", p.current_input},
                      {"current_standard", p.current_standard},
                      {"current_format", p.current_format},
                      {"timestamp_clock", p.timestamp_clock},
                      {"timestamp_source", p.timestamp_source}};
  j["inputs"] = nlohmann::json::array();
  for (const auto& in : p.inputs) {
    j["inputs"].push_back({{"index", in.index},
                           {"name", in.name},
                           {"analog", in.analog},
                           {"standards", in.standards}});
  }
  j["formats"] = nlohmann::json::array();
  for (const auto& f : p.formats) {
    nlohmann::json sizes = nlohmann::json::array();
    for (const auto& s : f.sizes) {
      sizes.push_back(
          {{"width_px", s.width_px}, {"height_px", s.height_px}, {"rates_hz", s.rates_hz}});
    }
    j["formats"].push_back({{"fourcc", f.fourcc},
                            {"description", f.description},
                            {"compressed", f.compressed},
                            {"sizes", sizes}});
  }
  j["controls"] = nlohmann::json::array();
  for (const auto& c : p.controls) {
    j["controls"].push_back({{"name", c.name},
                             {"min", c.minimum},
                             {"max", c.maximum},
                             {"step", c.step},
                             {"default", c.default_value},
                             {"value", c.value}});
  }
  return j;
}

void print_probe_text(const cam::V4l2Probe& p) {
  std::cout << "device:     " << p.card << " (driver " << p.driver << ", " << p.bus_info << ")\n";
  std::cout << "caps:      ";
  for (const auto& c : p.capability_names)
    std::cout << ' ' << c;
  std::cout << '\n';
  for (const auto& in : p.inputs) {
    std::cout << "input " << in.index << ":    " << in.name
              << (in.analog ? " (analog: " + in.standards + ")" : "")
              << (in.index == p.current_input ? "  [current]" : "") << '\n';
  }
  if (!p.current_standard.empty()) std::cout << "standard:   " << p.current_standard << '\n';
  for (const auto& f : p.formats) {
    std::cout << "format:     " << f.fourcc << " (" << f.description << ")";
    for (const auto& s : f.sizes) {
      std::cout << "  " << s.width_px << 'x' << s.height_px;
      for (double r : s.rates_hz)
        std::cout << " @" << r << "Hz";
    }
    std::cout << '\n';
  }
  std::cout << "current:    " << p.current_format << '\n';
  for (const auto& c : p.controls) {
    std::cout << "control:    " << c.name << " = " << c.value << " [" << c.minimum << ", "
              << c.maximum << "] step " << c.step << " default " << c.default_value << '\n';
  }
  std::cout << "timestamps: " << p.timestamp_clock << ", " << p.timestamp_source << '\n';
}

// Opens and starts the camera `uri` names; null after printing why, with the exit code in
// `exit_code` (2: the URI or its options are wrong, 1: the camera would not start).
std::unique_ptr<cam::Camera> open_started(const std::string& uri, const cam::Options& options,
                                          const char* subcommand, int& exit_code) {
  // Without the card the finding is that there is none: said on stdout (as probe says it), and
  // it is a failure (1), not a usage error.
  if (auto parsed = cam::parse_uri(uri);
      parsed && parsed->scheme == "v4l2" && !std::filesystem::exists(parsed->path)) {
    std::cout << "no " << parsed->path << '\n';
    std::cerr << "fbpf camera " << subcommand << ": no " << parsed->path << " (" << uri << ")\n";
    exit_code = 1;
    return nullptr;
  }
  auto camera = cam::open_camera(uri, options);
  if (!camera) {
    std::cerr << "fbpf camera " << subcommand << ": " << camera.error().message << '\n';
    exit_code = 2;
    return nullptr;
  }
  if (auto started = (*camera)->start(); !started) {
    std::cerr << "fbpf camera " << subcommand << ": " << started.error().message << '\n';
    exit_code = 1;
    return nullptr;
  }
  return std::move(*camera);
}

int run_probe(const CameraOptions& o) {
  auto options = base_options(o);
  if (!options) {
    std::cerr << "fbpf camera probe: " << options.error().message << '\n';
    return 2;
  }
  auto uri = cam::parse_uri(o.uri);
  if (!uri) {
    std::cerr << "fbpf camera probe: " << uri.error().message << '\n';
    return 2;
  }
  nlohmann::json out;
  if (uri->scheme == "v4l2") {
    auto p = cam::probe_v4l2(uri->path);
    if (!p) {
      // Without the card a probe's finding is that there is none: said on stdout as well.
      if (!std::filesystem::exists(uri->path)) {
        if (o.json) {
          std::cout << nlohmann::json{{"device", nullptr}, {"path", uri->path}}.dump() << '\n';
        } else {
          std::cout << "no " << uri->path << '\n';
        }
      }
      std::cerr << "fbpf camera probe: " << p.error().message << '\n';
      return 1;
    }
    if (o.json) {
      out["device"] = probe_json(*p);
    } else {
      print_probe_text(*p);
    }
  }
  // What streaming actually gives: the settled format and one frame.
  int exit_code = 0;
  const auto camera = open_started(o.uri, *options, "probe", exit_code);
  if (!camera) return exit_code;
  const cam::Format& f = camera->format();
  cam::FrameView frame;
  const cam::Status status = camera->next(frame, options->timeout_ms * core::kNsPerMs);
  if (o.json) {
    out["stream"] = format_json(f);
    out["first_frame"] = status == cam::Status::kFrame
                             ? nlohmann::json{{"sequence", frame.sequence},
                                              {"t_ns", frame.t_ns},
                                              {"latency_ns", frame.received_t_ns - frame.t_ns},
                                              {"field", cam::to_string(frame.field)}}
                             : nlohmann::json(cam::to_string(status));
    std::cout << out.dump() << '\n';
  } else {
    std::cout << "stream:     " << f.width_px << 'x' << f.height_px << " luma from "
              << cam::to_string(f.source_format) << ' ' << f.source_width_px << 'x'
              << f.source_height_px << " stride " << f.source_stride_bytes << ", "
              << cam::to_string(f.source_field) << ", " << f.rate_hz << " Hz (" << f.description
              << ")\n";
    if (status == cam::Status::kFrame) {
      std::cout << "frame:      sequence " << frame.sequence << ", t_ns " << frame.t_ns
                << ", kernel-to-user " << (frame.received_t_ns - frame.t_ns) / 1000 << " us, field "
                << cam::to_string(frame.field) << '\n';
    } else {
      std::cout << "frame:      " << cam::to_string(status) << ": " << camera->last_error() << '\n';
    }
  }
  if (status == cam::Status::kFrame) camera->release(frame);
  camera->stop();
  return status == cam::Status::kFrame ? 0 : 1;
}

int run_record(const CameraOptions& o) {
  auto options = base_options(o);
  if (!options) {
    std::cerr << "fbpf camera record: " << options.error().message << '\n';
    return 2;
  }
  int exit_code = 0;
  const auto camera = open_started(o.uri, *options, "record", exit_code);
  if (!camera) return exit_code;
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  const std::filesystem::path dir(o.out);
  std::ofstream csv(dir / "frames.csv");
  if (!csv) {
    std::cerr << "fbpf camera record: " << (dir / "frames.csv").string() << ": cannot write\n";
    return 1;
  }
  csv << "index,sequence,t_ns,received_t_ns,field,width_px,height_px,file\n";
  int recorded = 0;
  int timeouts_in_a_row = 0;
  while (recorded < o.frames) {
    cam::FrameView frame;
    const cam::Status status = camera->next(frame, options->timeout_ms * core::kNsPerMs);
    if (status == cam::Status::kEndOfStream) break;
    if (status != cam::Status::kFrame) {
      spdlog::warn("camera: {}: {}", cam::to_string(status), camera->last_error());
      if (status == cam::Status::kError || ++timeouts_in_a_row >= o.max_timeouts) {
        exit_code = 1;
        break;
      }
      continue;
    }
    timeouts_in_a_row = 0;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.png", recorded);
    const cv::Mat luma(frame.height_px, frame.width_px, CV_8U,
                       const_cast<std::uint8_t*>(frame.luma),
                       static_cast<std::size_t>(frame.stride_bytes));
    if (!cv::imwrite((dir / name).string(), luma)) {
      std::cerr << "fbpf camera record: " << (dir / name).string() << ": cannot write\n";
      camera->release(frame);
      exit_code = 1;
      break;
    }
    csv << recorded << ',' << frame.sequence << ',' << frame.t_ns << ',' << frame.received_t_ns
        << ',' << cam::to_string(frame.field) << ',' << frame.width_px << ',' << frame.height_px
        << ',' << name << '\n';
    camera->release(frame);
    ++recorded;
  }
  const nlohmann::json summary = {{"recorded", recorded},
                                  {"out", o.out},
                                  {"format", format_json(camera->format())},
                                  {"stats", stats_json(camera->stats())}};
  camera->stop();
  std::cout << summary.dump() << '\n';
  return exit_code;
}

}  // namespace

void add_camera_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<CameraOptions>();
  CLI::App* cmd =
      app.add_subcommand("camera",
                         "Camera tools. URIs: v4l2:///dev/..., file://clip, images:///dir/*.png, "
                         "sim://SOCKET; ?key=value parameters as in [camera] (e.g. ?field=top)");
  cmd->require_subcommand(1);
  CLI::App* probe = cmd->add_subcommand(
      "probe",
      "What a camera offers: capabilities, inputs, formats, sizes, rates, controls, "
      "timestamp source (V4L2), then the format streaming settles on and one frame");
  probe->add_option("URI", o->uri, "Camera URI")->required();
  probe->add_option("--config", o->config, "Configuration file; its [camera] table sets defaults")
      ->check(CLI::ExistingFile);
  probe->add_flag("--json", o->json, "One JSON object instead of text");
  probe->callback([o, &exit_code] { exit_code = run_probe(*o); });

  CLI::App* record = cmd->add_subcommand(
      "record",
      "Record frames: DIR/frame_NNNNNN.png (the luma) and DIR/frames.csv (index, "
      "sequence, t_ns, received_t_ns, field, width_px, height_px, file); prints a JSON summary");
  record->add_option("URI", o->uri, "Camera URI")->required();
  record->add_option("--frames", o->frames, "Frames to record (default 100)")
      ->check(CLI::PositiveNumber);
  record->add_option("--out", o->out, "Output directory")->required();
  record->add_option("--config", o->config, "Configuration file; its [camera] table sets defaults")
      ->check(CLI::ExistingFile);
  record
      ->add_option("--max-timeouts", o->max_timeouts,
                   "Give up after this many watchdog timeouts in a row (default 10)")
      ->check(CLI::PositiveNumber);
  record->callback([o, &exit_code] { exit_code = run_record(*o); });
}

}  // namespace fbpf::tool
