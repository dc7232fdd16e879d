// The V4L2 backend (`v4l2:///dev/...`): mmap streaming from a capture card, with the sequence of
// docs/realtime.md §8. QUERYCAP; input and TV standard on analog inputs; S_FMT with the driver's
// answer honoured (bytesperline, sizeimage, field); REQBUFS/QUERYBUF/mmap/QBUF/STREAMON; poll
// with a timeout as the watchdog; DQBUF until EAGAIN keeping only the newest buffer and
// re-queuing the rest at once; EINTR retried; error-flagged buffers skipped; the timestamp clock
// checked. YUYV is converted to luma, GREY copied, MJPEG decoded (only when the card offers
// nothing else: OpenCV's decoder allocates per frame). Fields: one 240-line field per frame or
// both as a 59.94 Hz stream, parity reported. A vanished device is reported and reopened with
// exponential back-off; sequence numbers continue across the reopen.
//
// Poll: on a character device poll() says when a buffer is done. When the node is not one
// (umockdev's fake device is a plain file, and plain files always poll readable), the wait falls
// back to DQBUF every kPollFallbackNs so that it does not spin.
// Thread context: see camera.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/common/units.hpp"
#include "drivers/camera/backoff.hpp"
#include "drivers/camera/camera.hpp"
#include "drivers/camera/options.hpp"

struct v4l2_buffer;
struct v4l2_capability;

namespace fbpf::drivers::camera {

class V4l2Camera final : public Camera {
 public:
  static constexpr std::int64_t kPollFallbackNs = core::kNsPerMs;
  static constexpr std::size_t kMaxBuffers = 32;

  // The steps of opening the device, in order. start() (and a reopen) fails with the error of
  // the first step that fails: the message names the device and the ioctl, Error::field the
  // step.
  static constexpr const char* kStepOpen = "open";                 // open, VIDIOC_QUERYCAP
  static constexpr const char* kStepInput = "input";               // VIDIOC_S_INPUT, VIDIOC_S_STD
  static constexpr const char* kStepPixelFormat = "pixel_format";  // VIDIOC_ENUM_FMT
  static constexpr const char* kStepFormat = "format";             // VIDIOC_S_FMT and its answer
  static constexpr const char* kStepBuffers = "buffers";           // REQBUFS, QUERYBUF, mmap
  static constexpr const char* kStepStream = "stream";             // VIDIOC_QBUF, VIDIOC_STREAMON

  V4l2Camera(std::string device_path, const Options& options);
  ~V4l2Camera() override;

  Expected<void> start() override;
  Status next(FrameView& out, std::int64_t timeout_ns) noexcept override;
  void stop() noexcept override;

  // Whether poll() on the node reports buffer completion (false for a plain file).
  [[nodiscard]] bool poll_reliable() const noexcept { return poll_reliable_; }
  // The buffers' timestamp source as QUERYBUF reported it: "end of frame", "start of exposure".
  [[nodiscard]] const char* timestamp_source() const noexcept { return timestamp_source_; }

 private:
  // How a buffer's lines are laid out (from the format's field, per buffer for ALTERNATE).
  enum class Layout : std::uint8_t {
    kProgressive,
    kWoven,
    kSequentialTb,
    kSequentialBt,
    kOneField
  };
  struct Mapping {
    void* data = nullptr;
    std::size_t length = 0;
  };
  struct MjpegDecoder;

  // Opens and configures the device and starts streaming: the steps below in order; the
  // device is closed again when one fails.
  Expected<void> open_device() noexcept;
  Expected<void> open_and_query(v4l2_capability& cap) noexcept;
  Expected<void> select_input(std::uint64_t& standard) noexcept;  // the TV standard, 0: none
  Expected<void> choose_pixel_format(std::uint32_t& want_fourcc) noexcept;
  Expected<void> set_format(std::uint32_t want_fourcc, int& width, int& height) noexcept;
  // The line layout of a V4L2 field order; none for a code this build does not know.
  static std::optional<Layout> layout_of(std::uint32_t v4l2_field) noexcept;
  double frame_rate(std::uint64_t standard, int height) noexcept;  // and the field order
  Expected<void> settle_format(const v4l2_capability& cap, int width, int height,
                               double rate_hz) noexcept;
  Expected<void> map_buffers() noexcept;
  Expected<void> stream_on() noexcept;
  // A step's failure with error_ as its message (closes the device); ioctl_failed() first says
  // which request failed and errno.
  Expected<void> step_failed(const char* step) noexcept;
  Expected<void> ioctl_failed(const char* step, const char* request) noexcept;
  void close_device() noexcept;
  void lose_device() noexcept;
  bool try_reopen() noexcept;
  int xioctl(unsigned long request, void* arg) noexcept;
  bool queue(std::uint32_t index) noexcept;
  // DQBUF until EAGAIN; the newest usable buffer, if any, goes to `newest`.
  enum class Drain : std::uint8_t { kNone, kGot, kLost, kError };
  Drain drain(v4l2_buffer& newest) noexcept;
  void account_sequence(std::uint32_t sequence, Field buffer_field) noexcept;
  Status deliver(const v4l2_buffer& buffer, FrameView& out) noexcept;
  bool extract(const std::uint8_t* base, Layout layout, Field which, std::uint8_t* dst) noexcept;
  [[nodiscard]] std::uint64_t unit_sequence(std::uint32_t sequence, Field buffer_field) const;
  void set_error(const char* format, ...) noexcept __attribute__((format(printf, 2, 3)));

  std::string path_;
  Options options_;
  std::unique_ptr<MjpegDecoder> mjpeg_;

  int fd_ = -1;
  bool streaming_ = false;
  bool poll_reliable_ = true;
  bool started_ = false;
  std::array<Mapping, kMaxBuffers> buffers_{};
  std::uint32_t buffer_count_ = 0;
  std::uint32_t fourcc_ = 0;
  std::uint32_t v4l2_field_ = 0;
  int bytesperline_ = 0;
  std::uint32_t sizeimage_ = 0;
  Layout layout_ = Layout::kProgressive;
  Field first_field_ = Field::kTop;  // temporal order of a frame's fields
  std::int64_t field_period_ns_ = 0;
  bool stamp_start_of_exposure_ = false;
  const char* timestamp_source_ = "unknown";

  // Sequence bookkeeping: units are frames, or fields in Field::kAlternate.
  bool have_last_ = false;
  std::uint64_t last_unit_ = 0;      // of the device's numbering since the last (re)open
  std::uint64_t sequence_base_ = 0;  // added to it so that numbers continue across reopens
  std::uint64_t last_delivered_ = 0;
  bool delivered_any_ = false;

  // Field::kAlternate from a woven buffer: its second field waits here for the next call.
  bool has_pending_ = false;
  FrameView pending_{};

  bool lost_ = false;
  Backoff backoff_;
};

}  // namespace fbpf::drivers::camera
