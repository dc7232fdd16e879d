// A fake V4L2 capture card for tests and benchmarks, behind umockdev (docs/testing.md): the
// node /dev/videoN exists only in the umockdev testbed, every ioctl on it lands in this class,
// and its mmap buffers are really shared (the node is a plain file that REQBUFS sizes and the
// fake writes frames into through its own mapping).
//
// Frames complete on a clock, as a real card's do: frame k is due at STREAMON + k * period and
// goes into the oldest queued buffer, or is lost when none is queued (its sequence number is
// used up all the same, so the client sees the gap). Completion is evaluated at each ioctl, in
// time order, which is equivalent to a timer (nothing can observe a frame between ioctls).
// With rate_hz = 0 a frame completes on demand: at the first DQBUF after one that said EAGAIN.
//
// Content is known: frame luma(x, y) = pattern(sequence, x, y) (pattern() below); chroma and
// bytesperline padding hold other values so that a wrong stride or byte order shows.
// Faults on demand: sequence gaps, EAGAIN, EINTR, error-flagged buffers, a bad timestamp clock,
// and the device vanishing and coming back.
// Thread context: the ioctl handler runs on umockdev's worker thread; every public function may
// be called from any thread (one mutex).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fbpf::test {

struct FakeV4l2Config {
  int width_px = 720;
  int height_px = 480;
  // Pixel formats ENUM_FMT lists, V4L2 fourccs; S_FMT of another gives the first.
  std::vector<std::uint32_t> formats;  // empty: YUYV only
  std::uint32_t field = 4;             // V4L2_FIELD_INTERLACED
  bool alternate_supported = false;    // S_FMT with V4L2_FIELD_ALTERNATE is granted
  int bytesperline_pad = 0;            // extra bytes at the end of each line
  double rate_hz = 30000.0 / 1001.0;   // frames (fields when alternate) per second; 0: on demand
  std::uint32_t timestamp_flags = 0x2000;  // V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | TSTAMP_SRC_EOF
  bool analog = true;                      // inputs list NTSC and PAL
  std::uint32_t max_buffers = 8;  // REQBUFS grants at most this many (below 2: a short card)
  bool fill_content = true;       // false: frames keep whatever the buffer held (benchmarks)
};

struct FakeFrameRecord {
  std::uint32_t sequence = 0;
  std::int64_t t_ns = 0;
  std::uint32_t field = 0;  // V4L2 field code of the buffer
  bool error = false;
};

// Faults, each applying to what happens next; inject() adds them to those still pending.
struct FakeV4l2Faults {
  std::uint32_t sequence_gap = 0;  // the next frame's number jumps by this much
  int eagain = 0;                  // the next `eagain` DQBUFs say EAGAIN
  int eintr = 0;                   // the next `eintr` ioctls say EINTR
  int error_frames = 0;            // the next `error_frames` frames carry V4L2_BUF_FLAG_ERROR
  int oversized_frames = 0;        // the next ones claim bytesused 0x80000000, beyond their buffer
};

// What the fake counted, at one instant.
struct FakeV4l2Counts {
  std::uint64_t lost_no_buffer = 0;  // frames due with no buffer queued
  int eintr_pending = 0;             // injected EINTRs not yet returned
  int eagain_pending = 0;            // injected EAGAINs not yet returned
  int stream_ons = 0;
  int opens = 0;
  std::uint64_t standard_set = 0;  // last S_STD value, 0 if none
  int input_set = -1;              // last S_INPUT value, -1 if none
};

class FakeV4l2Device {
 public:
  // Whether this process runs under umockdev's preload (the fake cannot work otherwise).
  static bool preload_active();

  // Creates the testbed (once per process) and the device node /dev/<name>.
  static std::unique_ptr<FakeV4l2Device> create(const FakeV4l2Config& config,
                                                const std::string& name = "video0");
  ~FakeV4l2Device();
  FakeV4l2Device(const FakeV4l2Device&) = delete;
  FakeV4l2Device& operator=(const FakeV4l2Device&) = delete;

  [[nodiscard]] std::string dev_path() const;  // "/dev/video0", as the client opens it
  [[nodiscard]] std::string uri() const { return "v4l2://" + dev_path(); }

  // The luma the fake draws for frame `sequence` at (x, y) of the full frame.
  static std::uint8_t pattern(std::uint32_t sequence, int x, int y) {
    return static_cast<std::uint8_t>(x + 2 * y + 37 * static_cast<int>(sequence));
  }

  void inject(const FakeV4l2Faults& faults);
  void vanish();    // unplugged: ioctls fail ENODEV, the node disappears
  void reappear();  // plugged in again, fresh state

  // What happened.
  [[nodiscard]] std::vector<FakeFrameRecord> completed() const;  // frames put into buffers
  [[nodiscard]] std::vector<FakeFrameRecord> dequeued() const;   // frames handed to a client
  [[nodiscard]] FakeV4l2Counts counts() const;

  struct State;

 private:
  FakeV4l2Device() = default;
  std::unique_ptr<State> state_;
};

}  // namespace fbpf::test
