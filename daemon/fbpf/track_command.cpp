// `fbpf track`: runs the vision tracker over a video file or an image sequence, printing one
// JSON object per frame (--json) or a readable summary, and optionally an overlay video or
// image sequence.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "core/vision/tracker.hpp"
#include "daemon/common/camera_calibration.hpp"
#include "daemon/common/config.hpp"
#include "daemon/fbpf/commands.hpp"
#include "drivers/camera/open_camera.hpp"
#include "drivers/camera/video_file_camera.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::tool {

namespace {

using core::vision::TrackResult;

struct TrackOptions {
  std::string input;
  bool json = false;
  std::string overlay;
  std::string calib;
  std::string config;
  std::optional<std::string> policy, model, selection, field;
  std::optional<int> max_features;
  long max_frames = -1;
};

// The camera CLIP names: a camera URI as given (drivers/camera/open_camera.hpp: v4l2://,
// file://, images://, sim://, paced as the URI says), or a plain path, read as fast as the
// tracker takes it: a directory as an image sequence (every image in it, sorted by name), a file
// as a video.
Expected<std::unique_ptr<drivers::camera::Camera>> open_input(const std::string& input) {
  namespace cam = drivers::camera;
  std::unique_ptr<cam::Camera> camera;
  if (input.find("://") != std::string::npos) {
    auto opened = cam::open_camera(input);
    if (!opened) return Unexpected(opened.error());
    camera = std::move(*opened);
  } else {
    cam::Options options;
    options.rate_hz = 0.0;  // as fast as next() is called
    const auto kind = std::filesystem::is_directory(input) ? cam::VideoFileCamera::Kind::kImages
                                                           : cam::VideoFileCamera::Kind::kClip;
    camera = std::make_unique<cam::VideoFileCamera>(kind, input, options);
  }
  if (auto started = camera->start(); !started) return Unexpected(started.error());
  return camera;
}

// One frame borrowed from the camera (no copy) as the tracker reads it.
struct Frame {
  drivers::camera::FrameView view;
  cv::Mat luma;  // a header over view.luma
};

// The next frame, or false at the end of the stream. `error` is set when the source failed, and
// with `strict` also when it skipped a frame it could not read (an unreadable image, a frame of
// another size): a plain path is the user's data, where that is an error.
bool next_frame(drivers::camera::Camera& camera, bool strict, Frame& frame, std::string& error) {
  namespace cam = drivers::camera;
  constexpr std::int64_t kCameraTimeoutNs = 2'000'000'000;
  const std::uint64_t bad_before = camera.stats().bad_frames;
  const cam::Status status = camera.next(frame.view, kCameraTimeoutNs);
  if (strict && camera.stats().bad_frames != bad_before) {
    error = camera.last_error();
    if (status == cam::Status::kFrame) camera.release(frame.view);
    return false;
  }
  if (status == cam::Status::kEndOfStream) return false;
  if (status != cam::Status::kFrame) {
    error = std::string(cam::to_string(status)) + ": " + camera.last_error();
    return false;
  }
  frame.luma = cv::Mat(frame.view.height_px, frame.view.width_px, CV_8U,
                       const_cast<std::uint8_t*>(frame.view.luma),
                       static_cast<std::size_t>(frame.view.stride_bytes));
  return true;
}

// Frames per second for the overlay video: the source's own rate, else the paced one, else 30.
double overlay_fps(const drivers::camera::Format& format) {
  if (format.source_rate_hz > 0.0) return format.source_rate_hz;
  return format.rate_hz > 0.0 ? format.rate_hz : 30.0;
}

// Frames drawn with their features: inliers green, tracked outliers red, new corners blue.
class Overlay {
 public:
  explicit Overlay(std::string out) : out_(std::move(out)) {
    std::string ext = std::filesystem::path(out_).extension().string();
    video_ = ext == ".avi" || ext == ".mp4" || ext == ".mkv" || ext == ".mov";
    if (!video_) std::filesystem::create_directories(out_);
  }

  bool write(const cv::Mat& grey, const TrackResult& r, double fps) {
    cv::Mat image;
    cv::cvtColor(grey, image, cv::COLOR_GRAY2BGR);
    for (const auto& f : r.features) {
      const cv::Point2f p = f.raw_px;
      if (f.age_frames == 0) {
        cv::circle(image, p, 2, cv::Scalar(255, 128, 0), 1, cv::LINE_AA);
        continue;
      }
      const cv::Scalar colour = f.inlier ? cv::Scalar(0, 220, 0) : cv::Scalar(0, 0, 255);
      cv::line(image, f.prev_raw_px, p, colour, 1, cv::LINE_AA);
      cv::circle(image, p, 3, colour, 1, cv::LINE_AA);
    }
    char text[128];
    std::snprintf(text, sizeof text, "frame %llu  inliers %d/%d  %s%s",
                  static_cast<unsigned long long>(r.frame_index), r.inlier_count, r.tracked_count,
                  std::string(core::vision::to_string(r.model)).c_str(), r.lost ? "  LOST" : "");
    cv::putText(image, text, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
    if (!video_) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06llu.png",
                    static_cast<unsigned long long>(count_++));
      return cv::imwrite((std::filesystem::path(out_) / name).string(), image);
    }
    if (!writer_.isOpened()) {
      const bool mp4 = std::filesystem::path(out_).extension() == ".mp4";
      const int codec = mp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                            : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
      if (!writer_.open(out_, codec, fps, image.size())) return false;
    }
    writer_.write(image);
    return true;
  }

 private:
  std::string out_;
  bool video_ = false;
  cv::VideoWriter writer_;
  std::uint64_t count_ = 0;
};

double ms(std::int64_t ns) {
  return std::round(static_cast<double>(ns) * 1e-3) * 1e-3;
}
double px(float v) {
  return std::round(static_cast<double>(v) * 1000.0) / 1000.0;
}

std::int64_t monotonic_ns(void*) {
  return drivers::platform::now_ns();
}

nlohmann::ordered_json frame_json(const TrackResult& r) {
  nlohmann::ordered_json j;
  j["frame"] = r.frame_index;
  j["inliers"] = r.inlier_count;
  j["model"] = std::string(core::vision::to_string(r.model));
  auto features = nlohmann::ordered_json::array();
  for (const auto& f : r.features) {
    nlohmann::ordered_json o;
    o["id"] = f.id;
    o["u"] = px(f.raw_px.x);
    o["v"] = px(f.raw_px.y);
    o["inlier"] = f.inlier;
    features.push_back(std::move(o));
  }
  j["features"] = std::move(features);
  j["ms"] = {{"detect", ms(r.times.detect_ns)},
             {"track", ms(r.times.track_ns)},
             {"model", ms(r.times.model_ns)},
             {"total", ms(r.times.total_ns)}};
  return j;
}

template <class Enum>
bool apply_choice(const std::optional<std::string>& text, Enum& out, int count,
                  const char* option) {
  if (!text) return true;
  for (int i = 0; i < count; ++i) {
    if (core::vision::to_string(static_cast<Enum>(i)) == *text) {
      out = static_cast<Enum>(i);
      return true;
    }
  }
  std::cerr << "fbpf track: " << option << ": unknown value \"" << *text << "\"\n";
  return false;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

int run_track(const TrackOptions& o) {
  config::Config cfg;
  if (!o.config.empty()) {
    auto loaded = config::load_config(o.config);
    if (!loaded) {
      std::cerr << "fbpf track: " << loaded.error().message << '\n';
      return 2;
    }
    cfg = std::move(*loaded);
  }
  core::vision::TrackerConfig tc = cfg.vision.tracker;
  if (o.max_features) tc.max_features = *o.max_features;
  if (!apply_choice(o.policy, tc.policy, 3, "--policy") ||
      !apply_choice(o.model, tc.model, 3, "--model") ||
      !apply_choice(o.selection, tc.selection, 2, "--selection")) {
    return 2;
  }
  if (o.field) {
    const auto field = core::vision::parse_parity(*o.field);
    if (!field) {
      std::cerr << "fbpf track: --field: expected none, even or odd\n";
      return 2;
    }
    tc.field = *field;
  }

  auto source = open_input(o.input);
  if (!source) {
    std::cerr << "fbpf track: " << source.error().message << '\n';
    return 2;
  }
  drivers::camera::Camera& input = **source;
  const bool strict = o.input.find("://") == std::string::npos;
  const double fps = overlay_fps(input.format());
  std::string read_error;
  Frame frame;
  bool have = next_frame(input, strict, frame, read_error);
  if (!have) {
    std::cerr << "fbpf track: " << (read_error.empty() ? o.input + ": no frames" : read_error)
              << '\n';
    return 2;
  }
  const cv::Mat& first = frame.luma;
  auto camera = o.calib.empty() ? config::camera_model_from(cfg.vision, first.cols, first.rows)
                                : config::load_camera_model(o.calib);
  if (!camera) {
    std::cerr << "fbpf track: " << camera.error().message << '\n';
    return 2;
  }
  if (camera->width_px() != first.cols || camera->height_px() != first.rows) {
    std::cerr << "fbpf track: frames are " << first.cols << "x" << first.rows
              << " but the camera model is " << camera->width_px() << "x" << camera->height_px()
              << '\n';
    return 2;
  }
  auto tracker = core::vision::Tracker::create(tc, *camera, {.now_ns = &monotonic_ns});
  if (!tracker) {
    std::cerr << "fbpf track: " << tracker.error().message << '\n';
    return 2;
  }
  std::optional<Overlay> overlay;
  if (!o.overlay.empty()) overlay.emplace(o.overlay);

  std::vector<double> total_ms;
  double inlier_sum = 0.0;
  int inlier_min = std::numeric_limits<int>::max();
  long frames = 0;
  // The running count only on a terminal (a log or a pipe gets no carriage returns).
  const bool progress = !o.json && ::isatty(STDERR_FILENO) == 1;
  long lost_frames = 0;
  double detect_ms = 0.0, track_ms = 0.0, model_ms = 0.0;
  for (; have && (o.max_frames < 0 || frames < o.max_frames);
       input.release(frame.view), have = next_frame(input, strict, frame, read_error)) {
    const TrackResult& r = tracker->process(frame.luma, monotonic_ns(nullptr));
    if (r.status != core::vision::FrameStatus::kOk) {
      spdlog::warn("frame {}: {}", frames, core::vision::to_string(r.status));
      ++frames;
      continue;
    }
    if (o.json) std::cout << frame_json(r).dump() << '\n';
    if (overlay && !overlay->write(frame.luma, r, fps)) {
      std::cerr << "fbpf track: " << o.overlay << ": cannot write the overlay\n";
      return 1;
    }
    if (r.frame_index > 0) {
      inlier_sum += r.inlier_count;
      inlier_min = std::min(inlier_min, r.inlier_count);
      lost_frames += r.lost ? 1 : 0;
    }
    total_ms.push_back(static_cast<double>(r.times.total_ns) * 1e-6);
    detect_ms += static_cast<double>(r.times.detect_ns) * 1e-6;
    track_ms += static_cast<double>(r.times.track_ns) * 1e-6;
    model_ms += static_cast<double>(r.times.model_ns) * 1e-6;
    ++frames;
    if (progress && frames % 10 == 0) {
      std::cerr << "\rframe " << frames << "  inliers " << r.inlier_count << "  " << std::flush;
    }
  }
  if (!read_error.empty()) {
    std::cerr << (progress ? "\n" : "") << "fbpf track: " << read_error << '\n';
    return 2;
  }
  const long tested = std::max<long>(1, static_cast<long>(total_ms.size()) - 1);
  if (progress) {
    std::cerr << '\n';
  }
  if (!o.json) {
    const double n = static_cast<double>(std::max<std::size_t>(1, total_ms.size()));
    std::printf("frames %ld (rejected %llu)\n", frames,
                static_cast<unsigned long long>(tracker->frames_rejected()));
    std::printf("policy %s, selection %s, model %s\n",
                std::string(core::vision::to_string(tc.policy)).c_str(),
                std::string(core::vision::to_string(tc.selection)).c_str(),
                std::string(core::vision::to_string(tc.model)).c_str());
    std::printf("inliers per frame: mean %.1f, min %d\n", inlier_sum / static_cast<double>(tested),
                inlier_min == std::numeric_limits<int>::max() ? 0 : inlier_min);
    std::printf("frames with localization lost: %ld\n", lost_frames);
    std::printf("ms per frame: p50 %.3f, p99 %.3f; mean detect %.3f, track %.3f, model %.3f\n",
                percentile(total_ms, 0.5), percentile(total_ms, 0.99), detect_ms / n, track_ms / n,
                model_ms / n);
  }
  return 0;
}

}  // namespace

void add_track_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<TrackOptions>();
  CLI::App* cmd = app.add_subcommand(
      "track",
      "Run the feature tracker on a video file or an image sequence (a directory, sorted by "
      "name). --json prints one object per frame: frame, inliers, model, features (id, u, v in "
      "raw pixels, inlier), ms (detect, track, model, total).");
  cmd->add_option("CLIP", o->input,
                  "Video file (anything OpenCV's videoio reads), directory, or camera URI "
                  "(v4l2:///dev/..., file://..., images:///dir/*.png, sim://SOCKET)")
      ->required()
      ->check(CLI::ExistingPath | CLI::Validator(
                                      [](std::string& v) {
                                        return v.find("://") != std::string::npos
                                                   ? std::string()
                                                   : std::string("not a camera URI");
                                      },
                                      "URI"));
  cmd->add_flag("--json", o->json, "One JSON object per frame on stdout");
  cmd->add_option("--overlay", o->overlay,
                  "Write frames with the features drawn: a video (.avi, .mp4, .mkv, .mov) or a "
                  "directory of PNGs");
  cmd->add_option(
         "--calib", o->calib,
         "Camera model: OpenCV YAML/XML, ROS camera_info YAML, Kalibr camchain, or TOML with "
         "[camera_model]")
      ->check(CLI::ExistingFile);
  cmd->add_option("--config", o->config, "Configuration file; its [vision] table sets defaults")
      ->check(CLI::ExistingFile);
  cmd->add_option("--policy", o->policy, "paper (default), refresh or persistent");
  cmd->add_option("--model", o->model, "homography (default), fundamental or auto");
  cmd->add_option("--selection", o->selection, "strongest (default) or grid");
  cmd->add_option("--field", o->field, "Interlaced video: none (default), even or odd");
  cmd->add_option("--max-features", o->max_features, "Corners per frame (default 100)")
      ->check(CLI::Range(1, 2000));
  cmd->add_option("--max-frames", o->max_frames, "Stop after this many frames")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([o, &exit_code] { exit_code = run_track(*o); });
}

}  // namespace fbpf::tool
