// Field modes of the V4L2 backend against the fake card (fake_v4l2_device.hpp): one field of an
// interlaced frame, both fields as a field-rate stream (woven frames split, or a driver's own
// alternate fields), and the refusal on a progressive card.
#include <cstdint>

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include "drivers/camera/v4l2_camera.hpp"
#include "tests/drivers/camera/v4l2_test_support.hpp"

namespace fbpf::drivers::camera {
namespace {

using namespace testing;  // v4l2_test_support.hpp

TEST(V4l2Camera, OneFieldPerFrameWithItsParityAndTime) {
  SKIP_UNLESS_PRELOADED();
  for (const Field mode : {Field::kTop, Field::kBottom}) {
    auto [fake, camera] = start_on_fake({}, {.field = mode});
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
  // Frame 0 is due at STREAMON, frame 1 half a second later: the second call finds the
  // waiting second field, not a newer frame (which would rightly supersede it).
  auto [fake, camera] = start_on_fake({.rate_hz = 2.0}, {.field = Field::kAlternate});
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
  // The card's rate is in fields.
  auto [fake, camera] = start_on_fake({.alternate_supported = true, .rate_hz = 60000.0 / 1001.0},
                                      {.field = Field::kAlternate});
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
  auto fake = test::FakeV4l2Device::create({.field = V4L2_FIELD_NONE, .analog = false});
  auto camera = open_camera(fake->uri(), {.field = Field::kTop});
  ASSERT_TRUE(camera);
  auto started = (*camera)->start();
  ASSERT_FALSE(started);
  EXPECT_NE(started.error().message.find("progressive"), std::string::npos);
  EXPECT_EQ(started.error().field, V4l2Camera::kStepFormat);
  EXPECT_EQ(fake->counts().standard_set, 0U) << "no TV standard on a non-analog input";
}

}  // namespace
}  // namespace fbpf::drivers::camera
