// Single-threaded contracts of the SPSC ring, the latest-value cell and the frame pool.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/rt/frame_pool.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/spsc_ring.hpp"

namespace fbpf::core::rt {
namespace {

TEST(SpscRing, FifoOrderFullAndEmpty) {
  SpscRing<int> ring(3);
  EXPECT_EQ(ring.capacity(), 3U);
  EXPECT_TRUE(ring.empty());
  EXPECT_EQ(ring.front(), nullptr);
  EXPECT_TRUE(ring.try_push(1));
  EXPECT_TRUE(ring.try_push(2));
  EXPECT_TRUE(ring.try_emplace(3));
  EXPECT_FALSE(ring.try_push(4)) << "a full ring refuses";
  EXPECT_EQ(ring.size(), 3U);
  ASSERT_NE(ring.front(), nullptr);
  EXPECT_EQ(*ring.front(), 1);
  ring.pop();
  EXPECT_TRUE(ring.try_push(4)) << "one pop makes room for one push";
  int out = 0;
  for (int expected : {2, 3, 4}) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, expected);
  }
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_TRUE(ring.empty());
}

TEST(SpscRing, WrapsAroundManyTimesWithCapacityOne) {
  SpscRing<std::uint64_t> ring(1);
  for (std::uint64_t i = 0; i < 1000; ++i) {
    ASSERT_TRUE(ring.try_push(i));
    ASSERT_FALSE(ring.try_push(i));
    std::uint64_t out = 0;
    ASSERT_TRUE(ring.try_pop(out));
    ASSERT_EQ(out, i);
  }
}

TEST(SpscRing, ZeroCapacityMeansOne) {
  SpscRing<int> ring(0);
  EXPECT_EQ(ring.capacity(), 1U);
  EXPECT_TRUE(ring.try_push(7));
  EXPECT_FALSE(ring.try_push(8));
}

TEST(SpscRing, HoldsMoveOnlyTypes) {
  SpscRing<std::unique_ptr<int>> ring(4);
  EXPECT_TRUE(ring.try_push(std::make_unique<int>(5)));
  // try_emplace builds the unique_ptr from the raw pointer in its slot: that is what is checked.
  EXPECT_TRUE(ring.try_emplace(new int(6)));  // NOLINT(cppcoreguidelines-owning-memory)
  auto full = std::make_unique<int>(9);
  EXPECT_TRUE(ring.try_push(std::move(full)));
  std::unique_ptr<int> out;
  ASSERT_TRUE(ring.try_pop(out));
  EXPECT_EQ(*out, 5);
  ASSERT_NE(ring.front(), nullptr);
  EXPECT_EQ(**ring.front(), 6);
}

TEST(SpscRing, DestroysWhatIsLeftAndWhatIsPopped) {
  auto counter = std::make_shared<int>(0);
  {
    SpscRing<std::shared_ptr<int>> ring(8);
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(ring.try_push(counter));
    }
    EXPECT_EQ(counter.use_count(), 6);
    ASSERT_NE(ring.front(), nullptr);
    ring.pop();
    EXPECT_EQ(counter.use_count(), 5) << "pop destroys the element";
  }
  EXPECT_EQ(counter.use_count(), 1) << "the destructor destroys the rest";
}

TEST(SpscRing, CopiesStrings) {
  SpscRing<std::string> ring(2);
  const std::string long_text(200, 'x');
  ASSERT_TRUE(ring.try_push(long_text));
  std::string out;
  ASSERT_TRUE(ring.try_pop(out));
  EXPECT_EQ(out, long_text);
}

struct Pose {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  std::int64_t stamp_ns = 0;
};

TEST(LatestCell, NeverWrittenLeavesOutputAlone) {
  LatestCell<Pose> cell;
  LatestReader<Pose> reader(cell);
  Pose out{1.0, 2.0, 3.0, 4};
  EXPECT_EQ(cell.generation(), 0U);
  EXPECT_EQ(cell.read(out), 0U);
  EXPECT_FALSE(reader.updated());
  const auto result = reader.read(out);
  EXPECT_EQ(result.status, ReadStatus::kNeverWritten);
  EXPECT_EQ(out.x_m, 1.0);
  EXPECT_EQ(out.stamp_ns, 4);
}

TEST(LatestCell, GenerationsFreshUnchangedAndMissed) {
  LatestCell<Pose> cell;
  LatestReader<Pose> reader(cell);
  Pose out;
  cell.publish({1.0, 0.0, 0.0, 10});
  EXPECT_EQ(cell.generation(), 1U);
  EXPECT_TRUE(reader.updated());
  auto result = reader.read(out);
  EXPECT_EQ(result.status, ReadStatus::kFresh);
  EXPECT_EQ(result.generation, 1U);
  EXPECT_EQ(result.missed, 0U);
  EXPECT_EQ(out.stamp_ns, 10);
  EXPECT_FALSE(reader.updated());

  result = reader.read(out);
  EXPECT_EQ(result.status, ReadStatus::kUnchanged);
  EXPECT_EQ(result.generation, 1U);

  for (int i = 2; i <= 5; ++i) {
    cell.publish({static_cast<double>(i), 0.0, 0.0, 10 * i});
  }
  result = reader.read(out);
  EXPECT_EQ(result.status, ReadStatus::kFresh);
  EXPECT_EQ(result.generation, 5U);
  EXPECT_EQ(result.missed, 3U) << "generations 2, 3, 4 were overwritten unseen";
  EXPECT_EQ(out.x_m, 5.0);
  EXPECT_EQ(reader.missed_total(), 3U);
  EXPECT_EQ(reader.busy_count(), 0U);
}

TEST(LatestCell, ReadersAreIndependent) {
  LatestCell<std::int64_t> cell;
  LatestReader<std::int64_t> early(cell);
  cell.publish(1);
  cell.publish(2);
  LatestReader<std::int64_t> late(cell);
  std::int64_t out = 0;
  EXPECT_EQ(early.read(out).missed, 1U);
  cell.publish(3);
  EXPECT_EQ(late.read(out).missed, 2U) << "a new reader counts everything before the newest";
  EXPECT_EQ(early.read(out).missed, 0U);
  EXPECT_EQ(out, 3);
}

TEST(LatestCell, OddSizedPayloadRoundTrips) {
  struct Odd {
    char text[13];
  };
  LatestCell<Odd> cell;
  Odd in{"hello, world"};
  cell.publish(in);
  Odd out{};
  EXPECT_EQ(cell.read(out), 1U);
  EXPECT_STREQ(out.text, "hello, world");
}

std::unique_ptr<FramePool> make_pool(std::size_t frames, std::size_t bytes) {
  auto pool = FramePool::create(frames, bytes);
  EXPECT_TRUE(pool.has_value());
  return std::move(pool).value();
}

TEST(FramePool, RejectsBadSizes) {
  auto too_few = FramePool::create(1, 100);
  ASSERT_FALSE(too_few.has_value());
  EXPECT_EQ(too_few.error().field, "frame_count");
  EXPECT_NE(too_few.error().message.find("at least 2"), std::string::npos);
  auto empty = FramePool::create(3, 0);
  ASSERT_FALSE(empty.has_value());
  EXPECT_EQ(empty.error().field, "frame_bytes");
}

TEST(FramePool, FramesAreAlignedZeroedAndDisjoint) {
  auto pool = make_pool(3, 100);
  std::vector<FrameHandle> frames;
  for (int i = 0; i < 3; ++i) {
    frames.push_back(pool->acquire());
    ASSERT_TRUE(frames.back());
    EXPECT_EQ(frames.back().data().size(), 100U);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(frames.back().data().data()) % 64, 0U);
    for (std::byte b : frames.back().data()) {
      ASSERT_EQ(b, std::byte{0});
    }
  }
  EXPECT_NE(frames[0].data().data(), frames[1].data().data());
  EXPECT_GE(frames[1].data().data() - frames[0].data().data(), 100);
  EXPECT_FALSE(pool->acquire()) << "all three held";
  EXPECT_EQ(pool->stats().starved, 1U);
  frames.clear();  // producer-side handles go back to the producer
  EXPECT_TRUE(pool->acquire());
}

TEST(FramePool, ConsumerGetsTheNewestOlderOnesAreDropped) {
  auto pool = make_pool(3, 16);
  for (std::uint64_t seq = 1; seq <= 5; ++seq) {
    FrameHandle frame = pool->acquire();
    ASSERT_TRUE(frame) << "the mailbox hands unseen frames back, so the producer never starves";
    frame.meta().sequence = seq;
    frame.data()[0] = static_cast<std::byte>(seq);
    pool->publish(std::move(frame));
    // The moved-from handle is empty: that is what is checked.
    EXPECT_FALSE(frame);  // NOLINT(bugprone-use-after-move)
  }
  FrameHandle newest = pool->take_newest();
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest.meta().sequence, 5U);
  EXPECT_EQ(newest.data()[0], std::byte{5});
  EXPECT_FALSE(pool->take_newest()) << "taken once";
  const auto stats = pool->stats();
  EXPECT_EQ(stats.published, 5U);
  EXPECT_EQ(stats.dropped, 4U);
  EXPECT_EQ(stats.taken, 1U);
  EXPECT_EQ(stats.starved, 0U);
}

TEST(FramePool, ConsumerHandsFramesBackThroughTheRing) {
  auto pool = make_pool(2, 8);
  FrameHandle a = pool->acquire();
  pool->publish(std::move(a));
  FrameHandle held = pool->take_newest();
  ASSERT_TRUE(held);
  FrameHandle b = pool->acquire();
  ASSERT_TRUE(b);
  EXPECT_NE(b.index(), held.index());
  EXPECT_FALSE(pool->acquire()) << "one filling, one held by the consumer";
  held.reset();
  FrameHandle again = pool->acquire();
  ASSERT_TRUE(again) << "the consumer's frame came back";
  EXPECT_EQ(pool->stats().starved, 1U);
}

TEST(FramePool, MoveAssignmentGivesTheOldFrameBack) {
  auto pool = make_pool(2, 8);
  FrameHandle a = pool->acquire();
  FrameHandle b = pool->acquire();
  EXPECT_FALSE(pool->acquire());
  a = std::move(b);  // a's frame goes back
  EXPECT_TRUE(a);
  EXPECT_FALSE(b);  // NOLINT(bugprone-use-after-move): moved-from handles are empty by contract
  EXPECT_TRUE(pool->acquire());
}

TEST(FramePool, WaitTimesOutWithoutAPublication) {
  auto pool = make_pool(3, 8);
  EXPECT_FALSE(pool->take_newest_wait(0));
  EXPECT_FALSE(pool->take_newest_wait(1'000'000));  // 1 ms
  FrameHandle frame = pool->acquire();
  frame.meta().sequence = 42;
  pool->publish(std::move(frame));
  FrameHandle got = pool->take_newest_wait(1'000'000);
  ASSERT_TRUE(got);
  EXPECT_EQ(got.meta().sequence, 42U);
}

}  // namespace
}  // namespace fbpf::core::rt
