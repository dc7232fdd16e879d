#include "drivers/camera/video_file_camera.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <glob.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/common/units.hpp"
#include "drivers/camera/luma_convert.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::camera {

namespace {
constexpr double kMaxPlausibleFps = 1000.0;
// FFmpeg reads every file format that matters; CAP_ANY would also try camera backends
// (gphoto2 enumerates USB devices, and leaks doing it).
constexpr int kBackend = cv::CAP_FFMPEG;

// The image files a directory holds: what OpenCV's codecs here read, by extension in any case.
bool is_image_file(const std::filesystem::directory_entry& entry) {
  std::string ext = entry.path().extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return entry.is_regular_file() &&
         (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
          ext == ".tiff" || ext == ".pgm" || ext == ".ppm");
}

// Any decoded picture as 8-bit grey: 16-bit samples scaled down, colour by OpenCV's BGR weights.
void to_grey(cv::Mat& decoded, cv::Mat& grey) {
  if (decoded.depth() != CV_8U) {
    decoded.convertTo(decoded, CV_8U, decoded.depth() == CV_16U ? 1.0 / 256.0 : 1.0);
  }
  if (decoded.channels() == 1) {
    decoded.copyTo(grey);
  } else if (decoded.channels() == 4) {
    cv::cvtColor(decoded, grey, cv::COLOR_BGRA2GRAY);
  } else {
    cv::cvtColor(decoded, grey, cv::COLOR_BGR2GRAY);
  }
}
}  // namespace

struct VideoFileCamera::Decoder {
  cv::VideoCapture capture;
  cv::Mat decoded;  // as the decoder gives it
  cv::Mat grey;     // 8-bit, one channel
};

VideoFileCamera::VideoFileCamera(Kind kind, std::string path, const Options& options)
    : kind_(kind),
      path_(std::move(path)),
      options_(options),
      decoder_(std::make_unique<Decoder>()) {}

VideoFileCamera::~VideoFileCamera() = default;

void VideoFileCamera::stop() noexcept {
  if (decoder_) decoder_->capture.release();
  started_ = false;
}

bool VideoFileCamera::rewind() noexcept {
  file_index_ = 0;
  if (kind_ == Kind::kImages) return !files_.empty();
  try {
    decoder_->capture.release();
    return decoder_->capture.open(path_, kBackend) && decoder_->capture.isOpened();
  } catch (...) {
    return false;
  }
}

bool VideoFileCamera::decode_next() noexcept {
  try {
    if (kind_ == Kind::kImages) {
      while (file_index_ < files_.size()) {
        const std::string& file = files_[file_index_++];
        decoder_->decoded = cv::imread(file, cv::IMREAD_UNCHANGED);
        if (!decoder_->decoded.empty()) {
          to_grey(decoder_->decoded, decoder_->grey);
          return true;
        }
        // Unreadable file: counted, skipped, named in last_error().
        std::snprintf(error_, sizeof error_, "%s: cannot read image", file.c_str());
        bump(counters_.bad_frames);
      }
      return false;
    }
    if (!decoder_->capture.read(decoder_->decoded) || decoder_->decoded.empty()) return false;
    to_grey(decoder_->decoded, decoder_->grey);
    return true;
  } catch (...) {
    bump(counters_.bad_frames);
    return false;
  }
}

bool VideoFileCamera::skip_next() noexcept {
  if (kind_ == Kind::kImages) {
    if (file_index_ >= files_.size()) return false;
    ++file_index_;
    return true;
  }
  try {
    return decoder_->capture.grab();
  } catch (...) {
    return false;
  }
}

Expected<void> VideoFileCamera::start() {
  if (started_) return {};
  double native_hz = kImagesRateHz;
  if (kind_ == Kind::kImages) {
    std::error_code ec;
    if (std::filesystem::is_directory(path_, ec)) {
      for (const auto& entry : std::filesystem::directory_iterator(path_, ec)) {
        if (is_image_file(entry)) files_.push_back(entry.path().string());
      }
      std::sort(files_.begin(), files_.end());
    } else {
      glob_t g{};
      const int r = ::glob(path_.c_str(), 0, nullptr, &g);
      for (std::size_t i = 0; r == 0 && i < g.gl_pathc; ++i)
        files_.emplace_back(g.gl_pathv[i]);
      ::globfree(&g);
    }
    if (files_.empty()) return make_error("images://" + path_ + ": no files match");
  } else {
    bool opened = false;
    try {
      opened = decoder_->capture.open(path_, kBackend) && decoder_->capture.isOpened();
    } catch (const cv::Exception& e) {
      return make_error("file://" + path_ + ": " + e.what());
    }
    if (!opened) return make_error("file://" + path_ + ": OpenCV cannot open this video");
    const double fps = decoder_->capture.get(cv::CAP_PROP_FPS);
    if (std::isfinite(fps) && fps > 0.0 && fps <= kMaxPlausibleFps) native_hz = fps;
  }
  if (!decode_next()) {
    return make_error((kind_ == Kind::kImages ? "images://" : "file://") + path_ +
                      ": no frame could be decoded");
  }
  const cv::Mat& g = decoder_->grey;
  pace_hz_ = options_.rate_hz < 0.0 ? native_hz : options_.rate_hz;
  period_ns_ =
      static_cast<std::int64_t>(core::kNsPerSecond / (pace_hz_ > 0.0 ? pace_hz_ : native_hz));
  format_ = Format{
      .width_px = g.cols,
      .height_px = g.rows,
      .stride_bytes = g.cols,
      .source_format = PixelFormat::kDecoded,
      .source_width_px = g.cols,
      .source_height_px = g.rows,
      .source_stride_bytes = g.cols,
      .source_size_bytes = static_cast<std::uint32_t>(g.cols * g.rows),
      .source_field = Field::kProgressive,
      .rate_hz = pace_hz_,
      .source_rate_hz = native_hz,
      .description = (kind_ == Kind::kImages ? std::to_string(files_.size()) + " images " + path_
                                             : "video file " + path_)};
  pool_.reset(static_cast<std::uint32_t>(options_.pool_slots),
              static_cast<std::size_t>(g.cols) * static_cast<std::size_t>(g.rows));
  have_decoded_first_ = true;
  start_t_ns_ = platform::now_ns();
  sequence_ = 0;
  started_ = true;
  return {};
}

Status VideoFileCamera::next(FrameView& out, std::int64_t timeout_ns) noexcept {
  if (!started_) return refuse_before_start("", path_.c_str());
  if (ended_) return Status::kEndOfStream;
  const std::int64_t now = platform::now_ns();
  if (pace_hz_ > 0.0) {
    const std::int64_t due = start_t_ns_ + static_cast<std::int64_t>(sequence_) * period_ns_;
    if (due > now + timeout_ns) {
      platform::sleep_until_ns(now + std::max<std::int64_t>(timeout_ns, 0));
      bump(counters_.timeouts);
      return Status::kTimeout;
    }
    platform::sleep_until_ns(due);
    // Late: the frames already due before the current one are superseded.
    const std::int64_t late_ns = platform::now_ns() - due;
    const auto behind = static_cast<std::uint64_t>(late_ns / period_ns_);
    for (std::uint64_t i = 0; i < behind; ++i) {
      if (have_decoded_first_) {
        have_decoded_first_ = false;
      } else if (!skip_next()) {
        break;
      }
      ++sequence_;
      bump(counters_.superseded);
    }
  }
  for (;;) {
    if (have_decoded_first_) {
      have_decoded_first_ = false;
    } else if (!decode_next()) {
      if (!options_.loop || !rewind() || !decode_next()) {
        ended_ = true;
        return Status::kEndOfStream;
      }
    }
    const cv::Mat& g = decoder_->grey;
    if (g.cols == format_.width_px && g.rows == format_.height_px && g.type() == CV_8UC1) break;
    // A frame of another size: counted, skipped, said in last_error().
    std::snprintf(error_, sizeof error_, "%s: frame %llu is %dx%d, not %dx%d as the first",
                  path_.c_str(), static_cast<unsigned long long>(sequence_), g.cols, g.rows,
                  format_.width_px, format_.height_px);
    bump(counters_.bad_frames);
    ++sequence_;
  }
  const std::uint32_t slot = pool_.acquire();
  if (slot == LumaPool::kNoSlot) {
    bump(counters_.pool_exhausted);
    ++sequence_;
    return Status::kPoolExhausted;
  }
  const cv::Mat& g = decoder_->grey;
  copy_luma(g.data, static_cast<int>(g.step[0]), pool_.data(slot), format_.stride_bytes,
            format_.width_px, format_.height_px);
  out = FrameView{.luma = pool_.data(slot),
                  .width_px = format_.width_px,
                  .height_px = format_.height_px,
                  .stride_bytes = format_.stride_bytes,
                  .t_ns = start_t_ns_ + static_cast<std::int64_t>(sequence_) * period_ns_,
                  .received_t_ns = platform::now_ns(),
                  .sequence = sequence_,
                  .field = Field::kProgressive,
                  .slot = slot};
  ++sequence_;
  bump(counters_.frames);
  return Status::kFrame;
}

}  // namespace fbpf::drivers::camera
