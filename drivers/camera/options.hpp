// How a camera is opened: the URI (docs/design.md §3) and the [camera] configuration table
// (config/fbpf.toml documents every key). Query parameters of the URI override the table, with
// the same names: `v4l2:///dev/video0?field=top&buffers=6`, `images:///data/run1/*.png?rate=0`.
// Thread context: thread-bound (start-up and tools).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/common/expected.hpp"
#include "drivers/camera/camera.hpp"

namespace fbpf::drivers::camera {

enum class FormatChoice : std::uint8_t { kAuto, kYuyv, kGrey, kMjpeg };
enum class VideoStandard : std::uint8_t { kNone, kNtsc, kPal };

struct Options {
  std::string uri = "v4l2:///dev/video0";
  // V4L2: the size asked of S_FMT (the driver's answer is used). Pixels, 16..4096.
  int width_px = 720;
  int height_px = 480;
  // V4L2 pixel format; auto takes GREY, else YUYV, else MJPEG, whichever the card lists first.
  FormatChoice format = FormatChoice::kAuto;
  // Interlaced video (configuration key camera.field): kProgressive ("frame") whole frames as
  // delivered (29.97 Hz for NTSC); kTop / kBottom ("top", "bottom") that field of each frame,
  // 720x240 at 29.97 Hz; kAlternate ("alternate") both fields as a 59.94 Hz stream of fields,
  // parity reported per frame.
  Field field = Field::kProgressive;
  // V4L2 input (composite, S-Video...) by index; -1 keeps the current one.
  int input = -1;
  // TV standard set on analog inputs (those that report standards); kNone leaves it.
  VideoStandard standard = VideoStandard::kNtsc;
  // V4L2 mmap buffers asked of REQBUFS (the driver may change the count). 2..32.
  int buffers = 4;
  // Luma frames in the pool (frames the consumer may hold at once, plus one). 2..64.
  int pool_slots = 4;
  // Device-loss reopen back-off: first retry after min, doubling up to max. Milliseconds.
  std::int64_t reopen_min_ms = 100;
  std::int64_t reopen_max_ms = 5000;
  // file:// and images://: frames per second to pace at; < 0 the source's own rate (a clip's
  // fps, 30 for images), 0 as fast as next() is called.
  double rate_hz = -1.0;
  bool loop = false;  // file:// and images:// start again at the end
  // The capture watchdog: next() waits this long for a frame before reporting a timeout.
  std::int64_t timeout_ms = 500;
};

[[nodiscard]] const char* to_string(FormatChoice choice);
[[nodiscard]] const char* to_string(VideoStandard standard);
// The configuration's names of Options::field: frame, top, bottom, alternate ("?" otherwise).
[[nodiscard]] const char* field_option_name(Field field);
[[nodiscard]] Expected<FormatChoice> parse_format_choice(std::string_view text);
[[nodiscard]] Expected<VideoStandard> parse_standard(std::string_view text);
[[nodiscard]] Expected<Field> parse_field_option(std::string_view text);

// A URI taken apart: `scheme://path?query`.
struct Uri {
  std::string scheme;  // v4l2, file, images, sim
  std::string path;    // /dev/video0, clip.mp4, /dir/*.png, /run/fbpf/camera.sock
  std::string query;   // k=v&k=v, without '?'
};

[[nodiscard]] Expected<Uri> parse_uri(std::string_view uri);

// Applies the query's k=v pairs (percent-decoded: core/common/uri_query.hpp) to `options`;
// unknown keys and bad values are errors naming them.
[[nodiscard]] Expected<void> apply_query(std::string_view query, Options& options);

// Range checks shared by the configuration loader and apply_query(); the error names the key.
[[nodiscard]] Expected<void> validate(const Options& options);

}  // namespace fbpf::drivers::camera
