// The V4L2 backend streaming from a fake capture card behind umockdev (fake_v4l2_device.hpp):
// content, timestamps, the newest-frame policy, faults, formats, the input, errors. Field modes
// are in v4l2_field_test.cpp, the probe and the camera tool in v4l2_tools_test.cpp.
#include "drivers/camera/v4l2_camera.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include "tests/drivers/camera/v4l2_test_support.hpp"
#include "tests/support/alloc_counter.hpp"

namespace fbpf::drivers::camera {
namespace {

using namespace testing;  // v4l2_test_support.hpp
using test::FakeV4l2Config;
using test::FakeV4l2Device;

TEST(V4l2Camera, StreamsKnownContentWithKernelTimestamps) {
  SKIP_UNLESS_PRELOADED();
  // The driver's stride, not 2 * width, must be used.
  auto [fake, camera] = start_on_fake({.bytesperline_pad = 64});
  ASSERT_TRUE(camera);
  const Format& f = camera->format();
  EXPECT_EQ(f.width_px, 720);
  EXPECT_EQ(f.height_px, 480);
  EXPECT_EQ(f.source_format, PixelFormat::kYuyv);
  EXPECT_EQ(f.source_stride_bytes, 720 * 2 + 64);
  EXPECT_EQ(f.source_field, Field::kInterlaced);
  EXPECT_NEAR(f.rate_hz, 29.97, 0.01);
  EXPECT_EQ(fake->counts().standard_set, V4L2_STD_NTSC_M);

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

TEST(V4l2Camera, NewestFramePolicyUnderASlowConsumer) {
  SKIP_UNLESS_PRELOADED();
  auto [fake, camera] = start_on_fake({});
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
  EXPECT_LE(s.drops, fake->counts().lost_no_buffer);
}

TEST(V4l2Camera, SequenceGapsAreCountedAsDrops) {
  SKIP_UNLESS_PRELOADED();
  // A frame whenever one is asked for: no losses of its own.
  auto [fake, camera] = start_on_fake({.rate_hz = 0.0});
  ASSERT_TRUE(camera);
  FrameView frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
    camera->release(frame);
  }
  fake->inject({.sequence_gap = 5});
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  EXPECT_EQ(frame.sequence, 3U + 5U);
  EXPECT_EQ(mismatches(frame, 8, 0, 1), 0);
  camera->release(frame);
  fake->inject({.sequence_gap = 2});
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  camera->release(frame);
  EXPECT_EQ(camera->stats().drops, 7U);
  EXPECT_EQ(camera->stats().drops, gaps(fake->dequeued()));
  EXPECT_EQ(fake->counts().lost_no_buffer, 0U);
}

TEST(V4l2Camera, RetriesEintrAndRidesOverEagain) {
  SKIP_UNLESS_PRELOADED();
  auto [fake, camera] = start_on_fake({.rate_hz = 0.0});
  ASSERT_TRUE(camera);
  // EINTR hits DQBUF and QBUF alike; EAGAIN: DQBUF says "nothing yet" though a frame is ready.
  fake->inject({.eagain = 3, .eintr = 5});
  for (int i = 0; i < 6; ++i) {
    FrameView frame;
    ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
    EXPECT_EQ(mismatches(frame, static_cast<std::uint32_t>(frame.sequence), 0, 1), 0);
    camera->release(frame);
  }
  EXPECT_EQ(fake->counts().eintr_pending, 0);
  EXPECT_EQ(fake->counts().eagain_pending, 0);
  const Stats s = camera->stats();
  EXPECT_EQ(s.interrupted, 5U);
  EXPECT_EQ(s.frames, 6U);
  EXPECT_EQ(s.timeouts, 0U);
}

TEST(V4l2Camera, ErrorFlaggedBuffersAreSkippedAndCounted) {
  SKIP_UNLESS_PRELOADED();
  auto [fake, camera] = start_on_fake({.rate_hz = 0.0});
  ASSERT_TRUE(camera);
  fake->inject({.error_frames = 3});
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
  auto [fake, camera] =
      start_on_fake({.rate_hz = 0.0, .timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN});
  ASSERT_TRUE(camera);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);
  EXPECT_EQ(frame.t_ns, frame.received_t_ns);
  EXPECT_EQ(camera->stats().timestamp_errors, 1U);
  camera->release(frame);
}

TEST(V4l2Camera, SurvivesTheDeviceVanishingAndReturning) {
  SKIP_UNLESS_PRELOADED();
  auto [fake, camera] = start_on_fake({.rate_hz = 0.0}, {.reopen_min_ms = 10, .reopen_max_ms = 40});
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
  EXPECT_EQ(fake->counts().stream_ons, 2) << "the returned device streams again";
}

TEST(V4l2Camera, GreyIsPassedThrough) {
  SKIP_UNLESS_PRELOADED();
  auto [fake, camera] = start_on_fake(
      {.formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY}, .bytesperline_pad = 16, .rate_hz = 0.0});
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
  auto [fake, camera] = start_on_fake({.formats = {V4L2_PIX_FMT_MJPEG}, .rate_hz = 0.0});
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

// issue 18: a driver that claims more bytes than its buffer holds (bytesused > length) gets
// the frame counted as bad; the decoder never reads past the buffer.
TEST(V4l2Camera, AnMjpegFrameLongerThanItsBufferIsCountedNotRead) {
  SKIP_UNLESS_PRELOADED();
  auto [fake, camera] = start_on_fake({.formats = {V4L2_PIX_FMT_MJPEG}, .rate_hz = 0.0});
  ASSERT_TRUE(camera);
  fake->inject({.oversized_frames = 1});
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame) << camera->last_error();
  EXPECT_EQ(camera->stats().bad_frames, 1U);
  camera->release(frame);
}

TEST(V4l2Camera, SetsTheConfiguredInput) {
  SKIP_UNLESS_PRELOADED();
  auto fake = FakeV4l2Device::create({});
  auto camera = open_started(fake->uri() + "?input=1&std=pal");
  ASSERT_TRUE(camera);
  EXPECT_EQ(fake->counts().input_set, 1);
  EXPECT_EQ(fake->counts().standard_set, V4L2_STD_PAL);
}

TEST(V4l2Camera, NoAllocationPerFrameAfterStart) {
  SKIP_UNLESS_PRELOADED();
  // Alternate fields: the most bookkeeping.
  auto [fake, camera] = start_on_fake({.rate_hz = 0.0}, {.field = Field::kAlternate});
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
  auto [fake, camera] = start_on_fake({.rate_hz = 2.0});  // slower than the timeout
  ASSERT_TRUE(camera);
  FrameView frame;
  ASSERT_EQ(camera->next(frame, kTimeoutNs), Status::kFrame);  // frame 0 is due at once
  camera->release(frame);
  EXPECT_EQ(camera->next(frame, 50'000'000), Status::kTimeout);
  EXPECT_EQ(camera->stats().timeouts, 1U);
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
    EXPECT_EQ(fake->counts().stream_ons, 0) << message;
  }
}

}  // namespace
}  // namespace fbpf::drivers::camera
