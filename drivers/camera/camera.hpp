// One interface for every frame source (docs/design.md §1, §3): a V4L2 capture card, a video file,
// an image sequence, the simulator's stream. The vision pipeline cannot tell them apart: each gives
// the newest 8-bit luma frame with a CLOCK_MONOTONIC timestamp, a sequence number and its field.
//
// Life cycle: open_camera(uri) (drivers/camera/open_camera.hpp) -> start() -> next()/release()
// ... -> stop(). start() allocates everything; after it, next() and release() never allocate,
// lock or throw, and next() blocks only in its own wait (poll or clock_nanosleep).
//
// Frames live in core/rt's FramePool (luma_pool.hpp). next() gives the capture thread a frame it
// holds; it either releases it, or publishes it to the pool, whose consumer (the vision thread)
// takes the newest with frames()->take_newest_wait() and reads it through from_meta().
//
// Thread context: open, start, next, release, publish, stop and format are thread-bound to one
// thread (the capture thread, the pool's producer). stats() may be called from any thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "core/common/expected.hpp"
#include "core/rt/frame_pool.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/vision/field.hpp"
#include "drivers/camera/luma_pool.hpp"
#include "drivers/platform/device_status.hpp"

namespace fbpf::drivers::camera {

// Which lines of the picture a frame holds (kProgressive, kInterlaced, kTop, kBottom), and what
// the caller asks for (Options::field): core/vision's one interlacing type.
using core::vision::Field;
using core::vision::to_string;

// One frame, borrowed from the camera's pool until release(). The luma plane is `height_px`
// rows of `width_px` bytes, rows `stride_bytes` apart.
struct FrameView {
  const std::uint8_t* luma = nullptr;
  int width_px = 0;
  int height_px = 0;
  int stride_bytes = 0;
  // When the source took the frame, CLOCK_MONOTONIC nanoseconds: the kernel's buffer timestamp
  // for V4L2 (end of frame for analog grabbers; for one field, that field's own time), the
  // simulator's stamp for sim://, the start time plus the frame's nominal offset for files.
  std::int64_t t_ns = 0;
  // CLOCK_MONOTONIC when this process got the frame (right after DQBUF / receive).
  std::int64_t received_t_ns = 0;
  // The source's frame counter. Gaps are frames the source dropped (counted in Stats::drops).
  // In Field::kAlternate it counts fields: 2 * frame sequence + (0 first field, 1 second).
  std::uint64_t sequence = 0;
  Field field = Field::kProgressive;
  // Pool slot that holds the luma; release() hands it back.
  std::uint32_t slot = 0;
};

// The pixel layout the source delivers before luma extraction.
enum class PixelFormat : std::uint8_t { kYuyv, kGrey, kMjpeg, kDecoded };

[[nodiscard]] const char* to_string(PixelFormat format);

// What start() settled on.
struct Format {
  int width_px = 0;   // of the luma frames next() returns
  int height_px = 0;  // (a field is half the frame's height)
  int stride_bytes = 0;
  PixelFormat source_format = PixelFormat::kDecoded;
  int source_width_px = 0;  // as the source delivers it (V4L2: what S_FMT returned)
  int source_height_px = 0;
  int source_stride_bytes = 0;          // V4L2 bytesperline
  std::uint32_t source_size_bytes = 0;  // V4L2 sizeimage
  Field source_field = Field::kProgressive;
  double rate_hz = 0.0;  // nominal frames (or fields) per second; 0 when unknown
  // The source's own rate where it has one apart from the pacing (a clip's fps, 30 for images;
  // file:// and images:// set it), else 0.
  double source_rate_hz = 0.0;
  std::string description;  // human-readable: driver, card, file name...
};

// Counters since start(), all monotonic. Written by the capture thread only, read anywhere.
struct Stats {
  std::uint64_t frames = 0;          // frames returned by next()
  std::uint64_t drops = 0;           // frames lost by the source: gaps in the sequence
  std::uint64_t superseded = 0;      // frames dequeued but replaced by a newer one (newest policy)
  std::uint64_t error_frames = 0;    // buffers flagged as corrupt (V4L2_BUF_FLAG_ERROR), skipped
  std::uint64_t bad_frames = 0;      // malformed input: bad stream header, bad size, bad JPEG
  std::uint64_t timeouts = 0;        // waits that ended with no frame (the watchdog)
  std::uint64_t interrupted = 0;     // system calls retried after EINTR
  std::uint64_t pool_exhausted = 0;  // frames dropped because every pool slot was held
  std::uint64_t device_lost = 0;     // times the device vanished
  std::uint64_t reopened = 0;        // times it came back and streams again
  std::uint64_t timestamp_errors = 0;  // frames whose clock or stamp was unusable
};

enum class Status : std::uint8_t {
  kFrame,          // `out` holds the newest frame
  kTimeout,        // no frame within the timeout (the camera watchdog)
  kDeviceLost,     // the source is gone; next() keeps trying to reopen it with back-off
  kEndOfStream,    // a file or image sequence ended (and does not loop)
  kPoolExhausted,  // a frame arrived but every pool slot is held by the consumer
  kError,          // another failure; last_error() says what
};

[[nodiscard]] const char* to_string(Status status);

class Camera {
 public:
  Camera() = default;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;
  virtual ~Camera() = default;

  // Configures the source, allocates the frame pool and starts streaming.
  virtual Expected<void> start() = 0;
  // Waits at most `timeout_ns` for a frame newer than the last one returned and gives the newest;
  // frames that arrived meanwhile are superseded. Never allocates, locks or throws.
  virtual Status next(FrameView& out, std::int64_t timeout_ns) noexcept = 0;
  // Gives a frame back to the pool (each frame exactly once: release or publish).
  void release(const FrameView& frame) noexcept { pool_.release(frame.slot); }
  // Hands a frame to the pool's consumer as the newest (an older untaken one is dropped).
  void publish(const FrameView& frame) noexcept;
  // The frame pool (valid after start()): its consumer side is for the thread frames go to.
  [[nodiscard]] core::rt::FramePool* frames() noexcept { return pool_.frames(); }
  // Stops streaming and frees the device's buffers. Frames still held stay readable until the
  // Camera is destroyed.
  virtual void stop() noexcept = 0;

  // Valid after start().
  [[nodiscard]] const Format& format() const { return format_; }
  // The last failure, as static or preformatted text (no allocation on the capture thread).
  [[nodiscard]] const char* last_error() const noexcept { return error_; }
  // The capture thread (the camera's own thread) hands last_error() to other threads: a copy
  // published through a latest cell (CaptureThread does it after every status but a frame).
  void publish_error() noexcept;
  // Any thread: the last published copy, or false when none was published (then last_error(),
  // on the camera's own thread, is the text).
  [[nodiscard]] bool published_error(std::array<char, 256>& out) const noexcept;
  // A snapshot of the counters. Any thread.
  [[nodiscard]] Stats stats() const noexcept;

 protected:
  // The capture thread's counters: single writer, relaxed (independent monotonic counts; no
  // other memory is published through them).
  struct Counters {
    std::atomic<std::uint64_t> frames{0}, drops{0}, superseded{0}, error_frames{0}, bad_frames{0},
        timeouts{0}, interrupted{0}, pool_exhausted{0}, device_lost{0}, reopened{0},
        timestamp_errors{0};
  };
  static void bump(std::atomic<std::uint64_t>& counter, std::uint64_t by = 1) noexcept {
    counter.store(counter.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
  }
  Counters counters_;
  LumaPool pool_;
  Format format_;         // what start() settled on; the backend fills it
  char error_[256] = "";  // last_error(): the backend writes it in place
  core::rt::LatestCell<std::array<char, 256>> published_error_;
  // next() before start(): says so in last_error(), naming the source (`scheme` + `path`).
  Status refuse_before_start(const char* scheme, const char* path) noexcept;
};

// The common device view (drivers/platform/device_status.hpp) of a camera whose last next() gave
// `last` (kFrame before the first call): open until a frame came, streaming on frames (and when
// the consumer holds every slot), lost on a timeout or a
// lost device, failed at the end of a stream or on kError (error: the Status and last_error()).
// Items are frames; errors corrupt, malformed and badly stamped frames; drops sequence gaps and
// frames the full pool refused. Any thread.
[[nodiscard]] platform::DeviceStatus device_status(const Camera& camera, Status last,
                                                   std::string_view uri,
                                                   std::int64_t t_ns) noexcept;

// FramePool metadata carries no field: the luma fourcc says it. 'GREY' a progressive frame,
// 'GRYI' woven fields, 'GRYT' a top field, 'GRYB' a bottom field.
[[nodiscard]] std::uint32_t luma_fourcc(Field field) noexcept;
// A published frame as the consumer sees it (the luma is the handle's data).
[[nodiscard]] FrameView from_meta(const core::rt::FrameMeta& meta, const std::uint8_t* luma,
                                  std::uint32_t slot) noexcept;

}  // namespace fbpf::drivers::camera
