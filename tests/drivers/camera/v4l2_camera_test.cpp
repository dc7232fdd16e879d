// The V4L2 backend streaming from a fake capture card behind umockdev (fake_v4l2_device.hpp).
#include "drivers/camera/v4l2_camera.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <thread>

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include "drivers/camera/open_camera.hpp"
#include "tests/drivers/camera/fake_v4l2_device.hpp"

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
      bad += f.luma[y * f.stride_bytes + x] !=
             FakeV4l2Device::pattern(device_sequence, x, row0 + row_step * y);
    }
  }
  return bad;
}

std::unique_ptr<Camera> open_started(const std::string& uri, Options options = {}) {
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

}  // namespace
}  // namespace fbpf::drivers::camera
