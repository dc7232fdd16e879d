// The recorded sources: `file://clip.mp4` (any video OpenCV's videoio reads) and
// `images:///dir/*.png` (a sorted glob; a directory means every image in it, sorted by name:
// png, jpg, jpeg, bmp, tif, tiff, pgm, ppm). Every picture becomes 8-bit grey the same way
// (16-bit samples scaled by 1/256, colour by OpenCV's BGR-to-grey weights). Frames are paced at
// the source's own rate (the clip's fps, 30 Hz for images), at `rate_hz`, or as fast as next()
// is called (`rate=0`). When paced, a slow consumer gets the frame that is due now and the ones
// it missed count as superseded, exactly as with a live camera. Timestamps are start time plus
// the frame's nominal offset (sequence / rate), CLOCK_MONOTONIC.
// Decoding runs in OpenCV (FFmpeg, libpng), which allocates inside; fbpf's own buffers are all
// allocated at start. These sources feed tools and tests, not the flight path.
// Thread context: see camera.hpp.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "drivers/camera/camera.hpp"
#include "drivers/camera/options.hpp"

namespace fbpf::drivers::camera {

class VideoFileCamera final : public Camera {
 public:
  enum class Kind : std::uint8_t { kClip, kImages };
  static constexpr double kImagesRateHz = 30.0;

  VideoFileCamera(Kind kind, std::string path, const Options& options);
  ~VideoFileCamera() override;

  Expected<void> start() override;
  Status next(FrameView& out, std::int64_t timeout_ns) noexcept override;
  void stop() noexcept override;

  // The image files an images:// URI names, sorted (empty for a clip). An unreadable one, or a
  // frame of another size than the first, is skipped, counted in Stats::bad_frames and named in
  // last_error().
  [[nodiscard]] const std::vector<std::string>& files() const noexcept { return files_; }

 private:
  struct Decoder;
  bool rewind() noexcept;
  // Decodes the next source frame into the decoder's grey image; false at the end.
  bool decode_next() noexcept;
  bool skip_next() noexcept;

  Kind kind_;
  std::string path_;
  Options options_;
  std::unique_ptr<Decoder> decoder_;
  std::vector<std::string> files_;
  std::size_t file_index_ = 0;
  bool started_ = false;
  bool ended_ = false;
  bool have_decoded_first_ = false;  // start() decoded frame 0 to learn the size
  double pace_hz_ = 0.0;             // 0: as fast as asked
  std::int64_t period_ns_ = 0;       // nominal frame period, for timestamps
  std::int64_t start_t_ns_ = 0;
  std::uint64_t sequence_ = 0;  // of the next frame
};

}  // namespace fbpf::drivers::camera
