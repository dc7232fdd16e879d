#include "drivers/camera/luma_convert.hpp"

#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "drivers/camera/luma_pool.hpp"

namespace fbpf::drivers::camera {
namespace {

// The SIMD path against the plain loop, over widths that exercise the 16-pixel tail, with
// padded strides and odd offsets.
TEST(LumaConvert, YuyvMatchesTheScalarReferenceForEveryWidth) {
  std::mt19937 rng(3);
  for (int width : {1, 2, 15, 16, 17, 31, 33, 64, 360, 719, 720}) {
    const int height = 7;
    const int src_stride = 2 * width + 5;
    const int dst_stride = width + 3;
    std::vector<std::uint8_t> src(static_cast<std::size_t>(src_stride * height) + 1);
    for (auto& b : src)
      b = static_cast<std::uint8_t>(rng());
    std::vector<std::uint8_t> fast(static_cast<std::size_t>(dst_stride * height), 0xAB);
    std::vector<std::uint8_t> slow(fast);
    // Start at an odd address: loads must not assume alignment.
    yuyv_to_luma(src.data() + 1, src_stride, fast.data(), dst_stride, width, height);
    yuyv_to_luma_scalar(src.data() + 1, src_stride, slow.data(), dst_stride, width, height);
    EXPECT_EQ(fast, slow) << "width " << width;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        ASSERT_EQ(fast[static_cast<std::size_t>(y * dst_stride + x)],
                  src[static_cast<std::size_t>(1 + y * src_stride + 2 * x)]);
      }
      for (int x = width; x < dst_stride; ++x) {
        ASSERT_EQ(fast[static_cast<std::size_t>(y * dst_stride + x)], 0xAB) << "wrote past a row";
      }
    }
  }
}

TEST(LumaConvert, OneFieldByDoublingTheStride) {
  const int width = 40, height = 10, stride = 2 * width;
  std::vector<std::uint8_t> src(static_cast<std::size_t>(stride * height));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      src[static_cast<std::size_t>(y * stride + 2 * x)] = static_cast<std::uint8_t>(y);
      src[static_cast<std::size_t>(y * stride + 2 * x + 1)] = 200;
    }
  }
  std::vector<std::uint8_t> bottom(static_cast<std::size_t>(width * height / 2));
  yuyv_to_luma(src.data() + stride, 2 * stride, bottom.data(), width, width, height / 2);
  for (int y = 0; y < height / 2; ++y) {
    EXPECT_EQ(bottom[static_cast<std::size_t>(y * width)], 2 * y + 1);
  }
}

TEST(LumaConvert, GreyCopyHonoursBothStrides) {
  const int width = 5, height = 3;
  std::vector<std::uint8_t> src = {1, 2, 3, 4, 5, 9, 9, 6, 7, 8, 9, 10, 9, 9, 11, 12, 13, 14, 15};
  std::vector<std::uint8_t> dst(static_cast<std::size_t>(6 * height), 0);
  copy_luma(src.data(), 7, dst.data(), 6, width, height);
  EXPECT_EQ(
      dst, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 0, 6, 7, 8, 9, 10, 0, 11, 12, 13, 14, 15, 0}));
}

TEST(LumaPool, FramesComeFromTheRtPoolAndGoBack) {
  LumaPool pool;
  pool.reset(3, 100);
  const auto a = pool.acquire();
  const auto b = pool.acquire();
  const auto c = pool.acquire();
  ASSERT_NE(c, LumaPool::kNoSlot);
  EXPECT_EQ(pool.acquire(), LumaPool::kNoSlot) << "all three held";
  EXPECT_EQ(pool.held_count(), 3U);
  pool.data(a)[99] = 7;  // the whole frame is ours
  pool.release(b);
  EXPECT_EQ(pool.acquire(), b);
  // Published frames go to the consumer side; the newest wins.
  pool.publish(a, {.sequence = 1});
  pool.publish(c, {.sequence = 2});
  auto taken = pool.frames()->take_newest();
  ASSERT_TRUE(taken);
  EXPECT_EQ(taken.meta().sequence, 2U);
  EXPECT_EQ(pool.frames()->stats().dropped, 1U);
}

}  // namespace
}  // namespace fbpf::drivers::camera
