// What the V4L2 tests share: the preload check, the fake's pattern check, and a started camera
// on a fresh fake card.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drivers/camera/open_camera.hpp"
#include "tests/drivers/camera/fake_v4l2_device.hpp"

namespace fbpf::drivers::camera::testing {

inline constexpr std::int64_t kTimeoutNs = 2'000'000'000;

// The fake works only under umockdev's preload, which ctest's wrapper gives.
#define SKIP_UNLESS_PRELOADED()                                                             \
  if (!::fbpf::test::FakeV4l2Device::preload_active()) {                                    \
    GTEST_SKIP() << "not under umockdev's preload (run through ctest: the test is wrapped " \
                    "by umockdev-wrapper)";                                                 \
  }

// Every luma pixel of `frame` against the fake's pattern for its sequence; `row0`/`row_step`
// map the frame's rows to the full frame's (a field is every other row).
inline int mismatches(const FrameView& f, std::uint32_t device_sequence, int row0, int row_step) {
  int bad = 0;
  for (int y = 0; y < f.height_px; ++y) {
    for (int x = 0; x < f.width_px; ++x) {
      if (f.luma[y * f.stride_bytes + x] !=
          test::FakeV4l2Device::pattern(device_sequence, x, row0 + row_step * y)) {
        ++bad;
      }
    }
  }
  return bad;
}

// Expected drops: gaps in the sequence numbers of the buffers the client dequeued.
inline std::uint64_t gaps(const std::vector<test::FakeFrameRecord>& dequeued) {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < dequeued.size(); ++i) {
    n += dequeued[i].sequence - dequeued[i - 1].sequence - 1;
  }
  return n;
}

// The camera `uri` names, opened and started; null (and a test failure) when either fails.
inline std::unique_ptr<Camera> open_started(const std::string& uri, const Options& options = {}) {
  auto camera = open_camera(uri, options);
  EXPECT_TRUE(camera) << (camera ? "" : camera.error().message);
  if (!camera) return nullptr;
  auto started = (*camera)->start();
  EXPECT_TRUE(started) << (started ? "" : started.error().message);
  if (!started) return nullptr;
  return std::move(*camera);
}

// A fake card of `config` and a camera started on it with `options` (null when it failed).
struct FakeRig {
  std::unique_ptr<test::FakeV4l2Device> fake;
  std::unique_ptr<Camera> camera;
};

inline FakeRig start_on_fake(const test::FakeV4l2Config& config, const Options& options = {}) {
  FakeRig rig;
  rig.fake = test::FakeV4l2Device::create(config);
  rig.camera = open_started(rig.fake->uri(), options);
  return rig;
}

}  // namespace fbpf::drivers::camera::testing
