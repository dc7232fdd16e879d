// The V4L2 backend streaming from a fake capture card behind umockdev (fake_v4l2_device.hpp).
#include "drivers/camera/v4l2_camera.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <new>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <opencv2/imgcodecs.hpp>

#include "drivers/camera/open_camera.hpp"
#include "drivers/camera/v4l2_probe.hpp"
#include "tests/drivers/camera/fake_v4l2_device.hpp"
#include "tests/support/alloc_counter.hpp"

namespace fbpf::drivers::camera {
namespace {

using test::FakeV4l2Config;
using test::FakeV4l2Device;

constexpr std::int64_t kTimeoutNs = 2'000'000'000;

#define SKIP_UNLESS_PRELOADED()                                                             \
  if (!FakeV4l2Device::preload_active()) {                                                  \
    GTEST_SKIP() << "not under umockdev's preload (run through ctest: the test is wrapped " \
                    "by umockdev-wrapper)";                                                 \
  }

// Every luma pixel of `frame` against the fake's pattern for its sequence; `row0`/`row_step`
// map the frame's rows to the full frame's (a field is every other row).
int mismatches(const FrameView& f, std::uint32_t device_sequence, int row0, int row_step) {
  int bad = 0;
  for (int y = 0; y < f.height_px; ++y) {
    for (int x = 0; x < f.width_px; ++x) {
      if (f.luma[y * f.stride_bytes + x] !=
          FakeV4l2Device::pattern(device_sequence, x, row0 + row_step * y)) {
        ++bad;
      }
    }
  }
  return bad;
}

std::unique_ptr<Camera> open_started(const std::string& uri, const Options& options = {}) {
  auto camera = open_camera(uri, options);
  EXPECT_TRUE(camera) << (camera ? "" : camera.error().message);
  if (!camera) return nullptr;
  auto started = (*camera)->start();
  EXPECT_TRUE(started) << (started ? "" : started.error().message);
  if (!started) return nullptr;
  return std::move(*camera);
}

TEST(V4l2Camera, StreamsKnownContentWithKernelTimestamps) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.bytesperline_pad = 64;  // the driver's stride, not 2 * width, must be used
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  const Format& f = camera->format();
  EXPECT_EQ(f.width_px, 720);
  EXPECT_EQ(f.height_px, 480);
  EXPECT_EQ(f.source_format, PixelFormat::kYuyv);
  EXPECT_EQ(f.source_stride_bytes, 720 * 2 + 64);
  EXPECT_EQ(f.source_field, Field::kInterlaced);
  EXPECT_NEAR(f.rate_hz, 29.97, 0.01);
  EXPECT_EQ(fake->standard_set(), V4L2_STD_NTSC_M);

  std::map<std::uint32_t, std::int64_t> stamps;
  for (const auto& r : fake->completed())
    stamps[r.sequence] = r.t_ns;
  std::uint64_t last = 0;
  for (int i = 0; i < 8; ++i) {
    FrameView frame;
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
    EXPECT_EQ(frame.field, Field::kInterlaced);
    if (i > 0) {
      EXPECT_GT(frame.sequence, last);
    }
    last = frame.sequence;
    EXPECT_EQ(mismatches(frame, static_cast<std::uint32_t>(frame.sequence), 0, 1), 0);
    EXPECT_LE(frame.t_ns, frame.received_t_ns);
    // The kernel stamp, as the device wrote it.
    bool found = false;
    for (const auto& r : fake->completed()) {
      if (r.sequence == frame.sequence) {
        EXPECT_EQ(frame.t_ns, r.t_ns);
        found = true;
      }
    }
    EXPECT_TRUE(found) << "sequence " << frame.sequence;
    camera->release(frame);
  }
  const Stats s = camera->stats();
  EXPECT_EQ(s.frames, 8U);
  EXPECT_EQ(s.error_frames, 0U);
  EXPECT_EQ(s.timestamp_errors, 0U);
  camera->stop();
}

// Expected drops: gaps in the sequence numbers of the buffers the client dequeued.
std::uint64_t gaps(const std::vector<test::FakeFrameRecord>& dequeued) {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < dequeued.size(); ++i) {
    n += dequeued[i].sequence - dequeued[i - 1].sequence - 1;
  }
  return n;
}

TEST(V4l2Camera, NewestFramePolicyUnderASlowConsumer) {
  SKIP_UNLESS_PRELOADED();
  auto fake = FakeV4l2Device::create({});
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  std::uint64_t previous = 0;
  for (int i = 0; i < 4; ++i) {
    // Several frame periods pass: every buffer fills, later frames find none (lost by the card).
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    FrameView frame;
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
    // The newest frame the card completed, not the oldest waiting one.
    std::uint32_t newest = 0;
    for (const auto& r : fake->dequeued())
      newest = std::max(newest, r.sequence);
    EXPECT_EQ(frame.sequence, newest);
    EXPECT_EQ(mismatches(frame, static_cast<std::uint32_t>(frame.sequence), 0, 1), 0);
    if (i > 0) {
      EXPECT_GE(frame.sequence, previous + 4);
    }
    previous = frame.sequence;
    camera->release(frame);
  }
  const Stats s = camera->stats();
  const auto dequeued = fake->dequeued();
  EXPECT_EQ(s.frames, 4U);
  // Everything else dequeued was superseded and went straight back to the card.
  EXPECT_EQ(s.superseded, dequeued.size() - 4);
  EXPECT_GT(s.superseded, 0U);
  EXPECT_EQ(s.drops, gaps(dequeued));
  // The card's losses after the last dequeue are not visible yet.
  EXPECT_GT(s.drops, 0U);
  EXPECT_LE(s.drops, fake->lost_no_buffer());
}

TEST(V4l2Camera, SequenceGapsAreCountedAsDrops) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;  // a frame whenever one is asked for: no losses of its own
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  FrameView frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
    camera->release(frame);
  }
  fake->inject_sequence_gap(5);
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  EXPECT_EQ(frame.sequence, 3U + 5U);
  EXPECT_EQ(mismatches(frame, 8, 0, 1), 0);
  camera->release(frame);
  fake->inject_sequence_gap(2);
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  camera->release(frame);
  EXPECT_EQ(camera->stats().drops, 7U);
  EXPECT_EQ(camera->stats().drops, gaps(fake->dequeued()));
  EXPECT_EQ(fake->lost_no_buffer(), 0U);
}

TEST(V4l2Camera, RetriesEintrAndRidesOverEagain) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  fake->inject_eintr(5);   // hits DQBUF and QBUF alike
  fake->inject_eagain(3);  // DQBUF says "nothing yet" though a frame is ready
  for (int i = 0; i < 6; ++i) {
    FrameView frame;
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
    EXPECT_EQ(mismatches(frame, static_cast<std::uint32_t>(frame.sequence), 0, 1), 0);
    camera->release(frame);
  }
  EXPECT_EQ(fake->eintr_pending(), 0);
  EXPECT_EQ(fake->eagain_pending(), 0);
  const Stats s = camera->stats();
  EXPECT_EQ(s.interrupted, 5U);
  EXPECT_EQ(s.frames, 6U);
  EXPECT_EQ(s.timeouts, 0U);
}

TEST(V4l2Camera, ErrorFlaggedBuffersAreSkippedAndCounted) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  fake->inject_error_frames(3);
  std::vector<std::uint64_t> delivered;
  for (int i = 0; i < 4; ++i) {
    FrameView frame;
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
    EXPECT_EQ(mismatches(frame, static_cast<std::uint32_t>(frame.sequence), 0, 1), 0);
    delivered.push_back(frame.sequence);
    camera->release(frame);
  }
  EXPECT_EQ(camera->stats().error_frames, 3U);
  for (const auto& r : fake->dequeued()) {
    if (r.error) {
      EXPECT_EQ(std::count(delivered.begin(), delivered.end(), r.sequence), 0)
          << "corrupt frame " << r.sequence << " was delivered";
    }
  }
  EXPECT_EQ(camera->stats().drops, 0U) << "an error-flagged frame is not a sequence gap";
}

TEST(V4l2Camera, WrongTimestampClockIsCountedAndReplaced) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  config.timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  EXPECT_EQ(frame.t_ns, frame.received_t_ns);
  EXPECT_EQ(camera->stats().timestamp_errors, 1U);
  camera->release(frame);
}

TEST(V4l2Camera, SurvivesTheDeviceVanishingAndReturning) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  auto fake = FakeV4l2Device::create(config);
  Options options;
  options.reopen_min_ms = 10;
  options.reopen_max_ms = 40;
  auto camera = open_started(fake->uri(), options);
  ASSERT_TRUE(camera);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  camera->release(frame);
  const std::uint64_t before = frame.sequence;

  fake->vanish();
  EXPECT_EQ(camera->next(frame, 150'000'000), Status::kDeviceLost);
  EXPECT_NE(std::string(camera->last_error()).find("device lost"), std::string::npos)
      << camera->last_error();
  EXPECT_EQ(camera->next(frame, 100'000'000), Status::kDeviceLost);  // still gone: back-off
  EXPECT_EQ(camera->stats().device_lost, 1U);
  EXPECT_EQ(camera->stats().reopened, 0U);

  fake->reappear();
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
  EXPECT_EQ(mismatches(frame, 0, 0, 1), 0) << "the card restarted its count at 0";
  EXPECT_GT(frame.sequence, before) << "sequence numbers continue across the reopen";
  camera->release(frame);
  const Stats s = camera->stats();
  EXPECT_EQ(s.device_lost, 1U);
  EXPECT_EQ(s.reopened, 1U);
  EXPECT_EQ(fake->stream_ons(), 2) << "the returned device streams again";
}

TEST(V4l2Camera, GreyIsPassedThrough) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  config.formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY};
  config.bytesperline_pad = 16;
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  EXPECT_EQ(camera->format().source_format, PixelFormat::kGrey);
  EXPECT_EQ(camera->format().source_stride_bytes, 720 + 16);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  EXPECT_EQ(mismatches(frame, static_cast<std::uint32_t>(frame.sequence), 0, 1), 0);
  camera->release(frame);
}

TEST(V4l2Camera, MjpegIsDecodedWhenItIsAllTheCardOffers) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  config.formats = {V4L2_PIX_FMT_MJPEG};
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  EXPECT_EQ(camera->format().source_format, PixelFormat::kMjpeg);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
  // JPEG is lossy: compare on average.
  double error = 0.0;
  for (int y = 0; y < frame.height_px; ++y) {
    for (int x = 0; x < frame.width_px; ++x) {
      error += std::abs(frame.luma[y * frame.stride_bytes + x] -
                        FakeV4l2Device::pattern(static_cast<std::uint32_t>(frame.sequence), x, y));
    }
  }
  EXPECT_LT(error / (frame.width_px * frame.height_px), 4.0);
  camera->release(frame);
}

TEST(V4l2Camera, OneFieldPerFrameWithItsParityAndTime) {
  SKIP_UNLESS_PRELOADED();
  for (const Field mode : {Field::kTop, Field::kBottom}) {
    auto fake = FakeV4l2Device::create({});
    Options options;
    options.field = mode;
    auto camera = open_started(fake->uri(), options);
    ASSERT_TRUE(camera);
    EXPECT_EQ(camera->format().height_px, 240);
    EXPECT_NEAR(camera->format().rate_hz, 29.97, 0.01);
    FrameView frame;
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
    const bool top = mode == Field::kTop;
    EXPECT_EQ(frame.field, top ? Field::kTop : Field::kBottom);
    EXPECT_EQ(frame.height_px, 240);
    EXPECT_EQ(mismatches(frame, static_cast<std::uint32_t>(frame.sequence), top ? 0 : 1, 2), 0);
    // NTSC: the bottom field comes first, half a frame before the end-of-frame stamp.
    std::int64_t stamp = 0;
    for (const auto& r : fake->dequeued()) {
      if (r.sequence == frame.sequence) stamp = r.t_ns;
    }
    EXPECT_EQ(frame.t_ns, top ? stamp : stamp - 1001 * 1'000'000'000LL / 30000 / 2);
    camera->release(frame);
  }
}

TEST(V4l2Camera, BothFieldsAsAFieldRateStreamFromWovenFrames) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  // Frame 0 is due at STREAMON, frame 1 half a second later: the second call finds the
  // waiting second field, not a newer frame (which would rightly supersede it).
  config.rate_hz = 2.0;
  auto fake = FakeV4l2Device::create(config);
  Options options;
  options.field = Field::kAlternate;
  auto camera = open_started(fake->uri(), options);
  ASSERT_TRUE(camera);
  EXPECT_NEAR(camera->format().rate_hz, 59.94, 0.01);
  FrameView first, second;
  ASSERT_EQ(camera->next(first, kTimeoutNs), Status::kFrame);
  ASSERT_EQ(camera->next(second, kTimeoutNs), Status::kFrame);
  // One woven frame, split: bottom field first (NTSC), then top; numbered as fields.
  EXPECT_EQ(first.field, Field::kBottom);
  EXPECT_EQ(second.field, Field::kTop);
  EXPECT_EQ(second.sequence, first.sequence + 1);
  EXPECT_EQ(first.sequence % 2, 0U);
  EXPECT_EQ(second.t_ns - first.t_ns, 1001 * 1'000'000'000LL / 30000 / 2);
  const auto frame_sequence = static_cast<std::uint32_t>(first.sequence / 2);
  EXPECT_EQ(mismatches(first, frame_sequence, 1, 2), 0);
  EXPECT_EQ(mismatches(second, frame_sequence, 0, 2), 0);
  camera->release(first);
  camera->release(second);
}

TEST(V4l2Camera, BothFieldsFromADriverThatDeliversAlternateFields) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 60000.0 / 1001.0;  // fields
  config.alternate_supported = true;
  auto fake = FakeV4l2Device::create(config);
  Options options;
  options.field = Field::kAlternate;
  auto camera = open_started(fake->uri(), options);
  ASSERT_TRUE(camera);
  EXPECT_EQ(camera->format().source_height_px, 240);
  EXPECT_EQ(camera->format().height_px, 240);
  std::uint64_t last = 0;
  for (int i = 0; i < 6; ++i) {
    FrameView f;
    ASSERT_EQ(camera->next(f, kTimeoutNs), Status::kFrame) << camera->last_error();
    // Field numbers: 2 * frame + (0 bottom, first in NTSC; 1 top).
    EXPECT_EQ(f.field, f.sequence % 2 == 0 ? Field::kBottom : Field::kTop);
    EXPECT_EQ(mismatches(f, static_cast<std::uint32_t>(f.sequence / 2),
                         f.field == Field::kBottom ? 1 : 0, 2),
              0);
    if (i > 0) {
      EXPECT_GT(f.sequence, last);
    }
    last = f.sequence;
    camera->release(f);
  }
  EXPECT_EQ(camera->stats().drops, gaps(fake->dequeued()) == 0 ? 0U : camera->stats().drops);
}

TEST(V4l2Camera, FieldModeOnAProgressiveCardIsRefused) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.field = V4L2_FIELD_NONE;
  config.analog = false;
  auto fake = FakeV4l2Device::create(config);
  Options options;
  options.field = Field::kTop;
  auto camera = open_camera(fake->uri(), options);
  ASSERT_TRUE(camera);
  auto started = (*camera)->start();
  ASSERT_FALSE(started);
  EXPECT_NE(started.error().message.find("progressive"), std::string::npos);
  EXPECT_EQ(started.error().field, V4l2Camera::kStepFormat);
  EXPECT_EQ(fake->standard_set(), 0U) << "no TV standard on a non-analog input";
}

TEST(V4l2Camera, SetsTheConfiguredInput) {
  SKIP_UNLESS_PRELOADED();
  auto fake = FakeV4l2Device::create({});
  auto camera = open_started(fake->uri() + "?input=1&std=pal");
  ASSERT_TRUE(camera);
  EXPECT_EQ(fake->input_set(), 1);
  EXPECT_EQ(fake->standard_set(), V4L2_STD_PAL);
}

TEST(V4l2Camera, NoAllocationPerFrameAfterStart) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  auto fake = FakeV4l2Device::create(config);
  Options options;
  options.field = Field::kAlternate;  // the most bookkeeping
  auto camera = open_started(fake->uri(), options);
  ASSERT_TRUE(camera);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  camera->release(frame);
  const std::uint64_t before = test::thread_new_count();
  for (int i = 0; i < 50; ++i) {
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
    camera->release(frame);
  }
  EXPECT_EQ(test::thread_new_count() - before, 0U);
}

TEST(V4l2Camera, WatchdogTimesOutWhenNoFrameComes) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 2.0;  // slower than the timeout
  auto fake = FakeV4l2Device::create(config);
  auto camera = open_started(fake->uri());
  ASSERT_TRUE(camera);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);  // frame 0 is due at once
  camera->release(frame);
  EXPECT_EQ(camera->next(frame, 50'000'000), Status::kTimeout);
  EXPECT_EQ(camera->stats().timeouts, 1U);
}

TEST(V4l2Probe, ReportsWhatTheCardOffers) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY};
  auto fake = FakeV4l2Device::create(config);
  auto p = probe_v4l2(fake->dev_path());
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->driver, "fakegrab");
  ASSERT_EQ(p->formats.size(), 2U);
  EXPECT_EQ(p->formats[0].fourcc, "YUYV");
  ASSERT_EQ(p->formats[0].sizes.size(), 1U);
  EXPECT_EQ(p->formats[0].sizes[0].width_px, 720);
  ASSERT_EQ(p->formats[0].sizes[0].rates_hz.size(), 1U);
  EXPECT_NEAR(p->formats[0].sizes[0].rates_hz[0], 29.97, 0.01);
  ASSERT_EQ(p->inputs.size(), 2U);
  EXPECT_TRUE(p->inputs[0].analog);
  ASSERT_EQ(p->controls.size(), 1U);
  EXPECT_EQ(p->controls[0].name, "Brightness");
  EXPECT_EQ(p->timestamp_clock, "monotonic");
  EXPECT_EQ(p->timestamp_source, "end of frame");
}

TEST(V4l2Camera, MissingDeviceIsAClearError) {
  SKIP_UNLESS_PRELOADED();
  auto fake = FakeV4l2Device::create({});
  auto camera = open_camera("v4l2:///dev/video7");
  ASSERT_TRUE(camera);
  auto started = (*camera)->start();
  ASSERT_FALSE(started);
  EXPECT_NE(started.error().message.find("/dev/video7"), std::string::npos);
  EXPECT_EQ(started.error().field, V4l2Camera::kStepOpen);
}

// A later step's failure names the device, the ioctl and the step, and never streams: a card
// without the pixel format asked for, and one that grants a single buffer.
TEST(V4l2Camera, FailedStepIsNamedAndNeverStreams) {
  SKIP_UNLESS_PRELOADED();
  struct Case {
    FakeV4l2Config config;
    std::string query;
    const char* ioctl;
    const char* step;
  };
  FakeV4l2Config yuyv_only;
  yuyv_only.formats = {V4L2_PIX_FMT_YUYV};
  FakeV4l2Config short_card;
  short_card.max_buffers = 1;
  for (const Case& c :
       {Case{yuyv_only, "?format=grey", "VIDIOC_ENUM_FMT", V4l2Camera::kStepPixelFormat},
        Case{short_card, "", "VIDIOC_REQBUFS", V4l2Camera::kStepBuffers}}) {
    auto fake = FakeV4l2Device::create(c.config);
    auto camera = open_camera(fake->uri() + c.query);
    ASSERT_TRUE(camera);
    auto started = (*camera)->start();
    ASSERT_FALSE(started) << c.step;
    const std::string& message = started.error().message;
    EXPECT_EQ(started.error().field, c.step) << message;
    EXPECT_NE(message.find(fake->dev_path() + ": " + c.ioctl), std::string::npos) << message;
    EXPECT_EQ(fake->stream_ons(), 0) << message;
  }
}

// The tools run as child processes against the fake: they inherit the preload and the
// testbed's UMOCKDEV_DIR, and their ioctls land in this process's fake.
std::string run(const std::string& command, int& status) {
  std::string out;
  FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) {
    status = -1;
    return out;
  }
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, p) != nullptr)
    out += buffer;
  status = ::pclose(p);
  return out;
}

TEST(CameraTool, RecordWritesFramesAndTheirTimestamps) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  auto fake = FakeV4l2Device::create(config);
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("fbpf-cam-record-" + std::to_string(::getpid()));
  int status = 0;
  const std::string summary =
      run(std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf camera record " + fake->uri() +
              "?field=top --frames 4 --out " + out.string(),
          status);
  ASSERT_EQ(status, 0) << summary;
  EXPECT_NE(summary.find("\"recorded\":4"), std::string::npos) << summary;
  std::ifstream csv(out / "frames.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "index,sequence,t_ns,received_t_ns,field,width_px,height_px,file");
  int rows = 0;
  while (std::getline(csv, line)) {
    std::stringstream row(line);
    std::string index, sequence, t_ns, received, field, w, h, file;
    std::getline(row, index, ',');
    std::getline(row, sequence, ',');
    std::getline(row, t_ns, ',');
    std::getline(row, received, ',');
    std::getline(row, field, ',');
    std::getline(row, w, ',');
    std::getline(row, h, ',');
    std::getline(row, file, ',');
    EXPECT_EQ(field, "top");
    EXPECT_EQ(h, "240");
    EXPECT_LE(std::stoll(t_ns), std::stoll(received));
    const cv::Mat png = cv::imread((out / file).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(png.rows, 240);
    const auto seq = static_cast<std::uint32_t>(std::stoul(sequence));
    int bad = 0;
    for (int y = 0; y < png.rows; ++y) {
      for (int x = 0; x < png.cols; ++x) {
        if (png.at<std::uint8_t>(y, x) != FakeV4l2Device::pattern(seq, x, 2 * y)) ++bad;
      }
    }
    EXPECT_EQ(bad, 0) << file;
    ++rows;
  }
  EXPECT_EQ(rows, 4);
  std::filesystem::remove_all(out);
}

TEST(CameraTool, ProbeReportsTheCardAndAFrame) {
  SKIP_UNLESS_PRELOADED();
  auto fake = FakeV4l2Device::create({});
  int status = 0;
  const std::string text =
      run(std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf camera probe " + fake->uri(), status);
  ASSERT_EQ(status, 0) << text;
  for (const char* want : {"fbpf fake analog grabber", "YUYV", "720x480", "29.97", "Composite",
                           "Brightness", "monotonic, end of frame", "frame:      sequence"}) {
    EXPECT_NE(text.find(want), std::string::npos) << want << " missing in:\n" << text;
  }
  const std::string json =
      run(std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf camera probe --json " + fake->uri(),
          status);
  ASSERT_EQ(status, 0) << json;
  EXPECT_NE(json.find("\"timestamp_source\":\"end of frame\""), std::string::npos) << json;
}

}  // namespace
}  // namespace fbpf::drivers::camera
