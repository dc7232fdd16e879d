// Two- and three-thread stress tests of the lock-free primitives: checksummed payloads prove
// that nothing is lost, duplicated, reordered or torn. Label `threads`: TSan runs them, with
// an eighth of the operations (an instrumented atomic costs far more) so each stays within seconds.
#include <array>
#include <atomic>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>
#include <spdlog/logger.h>
#include <spdlog/sinks/base_sink.h>

#include "core/rt/event_log.hpp"
#include "core/rt/frame_pool.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/rt/trace_buffer.hpp"
#include "drivers/platform/event_drain.hpp"
#include "tests/support/sanitizers.hpp"

namespace fbpf::core::rt {
namespace {

using ::fbpf::drivers::platform::EventCatalog;
using ::fbpf::drivers::platform::EventDrain;

constexpr std::uint64_t kScale = fbpf::test::kThreadSanitizer ? 1 : 8;

// 64-bit mix (splitmix64's finaliser): every payload word depends on the sequence number.
constexpr std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

struct Payload {
  std::uint64_t sequence = 0;
  std::array<std::uint64_t, 5> words{};
  std::uint64_t checksum = 0;

  static Payload make(std::uint64_t sequence) {
    Payload p;
    p.sequence = sequence;
    std::uint64_t sum = mix(sequence);
    for (std::size_t i = 0; i < p.words.size(); ++i) {
      p.words[i] = mix(sequence * 8 + i);
      sum ^= p.words[i] + i;
    }
    p.checksum = sum;
    return p;
  }
  [[nodiscard]] bool valid() const {
    std::uint64_t sum = mix(sequence);
    for (std::size_t i = 0; i < words.size(); ++i) {
      if (words[i] != mix(sequence * 8 + i)) {
        return false;
      }
      sum ^= words[i] + i;
    }
    return sum == checksum;
  }
};

TEST(SpscRingStress, MillionsOfPayloadsArriveOnceInOrderWhole) {
  const std::uint64_t count = 500'000 * kScale;
  SpscRing<Payload> ring(1024);
  std::thread producer([&] {
    for (std::uint64_t seq = 1; seq <= count;) {
      if (ring.try_push(Payload::make(seq))) {
        ++seq;
      } else {
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t expected = 1;
  std::uint64_t corrupt = 0;
  std::uint64_t out_of_order = 0;
  while (expected <= count) {
    const Payload* p = ring.front();
    if (p == nullptr) {
      std::this_thread::yield();
      continue;
    }
    corrupt += p->valid() ? 0U : 1U;
    out_of_order += p->sequence == expected ? 0U : 1U;
    expected = p->sequence + 1;
    ring.pop();
  }
  producer.join();
  EXPECT_EQ(corrupt, 0U);
  EXPECT_EQ(out_of_order, 0U) << "a gap is a loss, a repeat a duplicate";
  EXPECT_TRUE(ring.empty());
}

TEST(SpscRingStress, MoveOnlyPayloadsThroughASmallRing) {
  const std::uint64_t count = 40'000 * kScale;
  SpscRing<std::unique_ptr<Payload>> ring(64);  // small: full and empty are hit often
  std::thread producer([&] {
    for (std::uint64_t seq = 1; seq <= count; ++seq) {
      auto p = std::make_unique<Payload>(Payload::make(seq));
      while (!ring.try_push(std::move(p))) {
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t bad = 0;
  std::uint64_t expected = 1;
  std::unique_ptr<Payload> p;
  while (expected <= count) {
    if (!ring.try_pop(p)) {
      std::this_thread::yield();
      continue;
    }
    bad += (p->valid() && p->sequence == expected) ? 0U : 1U;
    expected = p->sequence + 1;
  }
  producer.join();
  EXPECT_EQ(bad, 0U);
}

TEST(LatestCellStress, ReadersNeverSeeATornValueAndCountEveryGeneration) {
  const std::uint64_t publications = 250'000 * kScale;
  LatestCell<Payload> cell;
  std::atomic<bool> done{false};
  struct ReaderTally {
    std::uint64_t torn = 0;
    std::uint64_t wrong_generation = 0;
    std::uint64_t backwards = 0;
    std::uint64_t fresh = 0;
    std::uint64_t seen_plus_missed = 0;
    std::uint64_t last_generation = 0;
  };
  std::array<ReaderTally, 2> tallies{};
  auto read_loop = [&](ReaderTally& tally) {
    LatestReader<Payload> reader(cell);
    Payload value;
    std::uint64_t previous = 0;
    // Read until the writer is done and the last publication has been seen.
    while (!done.load(std::memory_order_acquire) || reader.last_generation() != publications) {
      const auto result = reader.read(value);
      if (result.status != ReadStatus::kFresh) {
        continue;
      }
      ++tally.fresh;
      tally.torn += value.valid() ? 0U : 1U;
      tally.wrong_generation += value.sequence == result.generation ? 0U : 1U;
      tally.backwards += result.generation > previous ? 0U : 1U;
      tally.seen_plus_missed += 1 + result.missed;
      previous = result.generation;
    }
    tally.last_generation = reader.last_generation();
    EXPECT_EQ(reader.missed_total() + tally.fresh, publications);
  };
  std::thread reader_a(read_loop, std::ref(tallies[0]));
  std::thread reader_b(read_loop, std::ref(tallies[1]));
  for (std::uint64_t seq = 1; seq <= publications; ++seq) {
    cell.publish(Payload::make(seq));  // generation == sequence: the writer's n-th publication
  }
  done.store(true, std::memory_order_release);
  reader_a.join();
  reader_b.join();
  for (const auto& tally : tallies) {
    EXPECT_EQ(tally.torn, 0U);
    EXPECT_EQ(tally.wrong_generation, 0U);
    EXPECT_EQ(tally.backwards, 0U);
    EXPECT_GT(tally.fresh, 0U);
    EXPECT_EQ(tally.seen_plus_missed, publications) << "every generation seen or counted missed";
    EXPECT_EQ(tally.last_generation, publications);
  }
}

TEST(FramePoolStress, ConsumerFramesAreNeverOverwrittenAndAccountingAddsUp) {
  const std::uint64_t frames_to_send = 100'000 * kScale;
  constexpr std::size_t kFrameBytes = 256;
  auto created = FramePool::create(4, kFrameBytes);
  ASSERT_TRUE(created.has_value());
  FramePool& pool = **created;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t seq = 1; seq <= frames_to_send;) {
      FrameHandle frame = pool.acquire();
      if (!frame) {
        std::this_thread::yield();
        continue;
      }
      auto* words = reinterpret_cast<std::uint64_t*>(frame.data().data());
      for (std::size_t i = 0; i < kFrameBytes / 8; ++i) {
        words[i] = mix(seq * 64 + i);
      }
      frame.meta().sequence = seq;
      frame.meta().size_bytes = kFrameBytes;
      pool.publish(std::move(frame));
      ++seq;
    }
    done.store(true, std::memory_order_release);
  });
  auto frame_ok = [](const FrameHandle& frame) {
    const auto* words = reinterpret_cast<const std::uint64_t*>(frame.data().data());
    for (std::size_t i = 0; i < kFrameBytes / 8; ++i) {
      if (words[i] != mix(frame.meta().sequence * 64 + i)) {
        return false;
      }
    }
    return true;
  };
  std::uint64_t taken = 0;
  std::uint64_t corrupt = 0;
  std::uint64_t backwards = 0;
  std::uint64_t previous = 0;
  FrameHandle kept;  // holds one frame across takes, as a slow consumer would
  while (true) {
    const bool finished = done.load(std::memory_order_acquire);
    FrameHandle frame = pool.take_newest_wait(1'000'000);
    if (!frame) {
      if (finished) {
        break;
      }
      continue;
    }
    ++taken;
    backwards += frame.meta().sequence > previous ? 0U : 1U;
    previous = frame.meta().sequence;
    corrupt += frame_ok(frame) ? 0U : 1U;
    std::this_thread::yield();  // give the producer time to try to reuse this frame
    corrupt += frame_ok(frame) ? 0U : 1U;
    if (kept) {
      corrupt += frame_ok(kept) ? 0U : 1U;
    }
    kept = std::move(frame);
  }
  producer.join();
  const auto stats = pool.stats();
  EXPECT_EQ(corrupt, 0U);
  EXPECT_EQ(backwards, 0U);
  EXPECT_EQ(previous, frames_to_send) << "the last frame is always delivered";
  EXPECT_EQ(stats.published, frames_to_send);
  EXPECT_EQ(stats.taken, taken);
  EXPECT_EQ(stats.published, stats.taken + stats.dropped);
}

TEST(TraceBufferStress, SnapshotsWhileRecordingHoldOnlyWholeEventsInOrder) {
  const std::uint64_t events = 250'000 * kScale;
  TraceBuffer trace(512);
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 0; i < events; ++i) {
      const auto t = static_cast<std::int64_t>(i);
      // Every field is a function of the index, so a torn event cannot pass the check.
      trace.slice("stage", t * 1000, t * 1000 + static_cast<std::int64_t>(mix(i) % 1000),
                  static_cast<std::int64_t>(mix(i + 1) >> 1));
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t snapshots = 0;
  std::uint64_t bad = 0;
  while (!done.load(std::memory_order_acquire) || snapshots == 0) {
    const std::vector<TraceEvent> held = trace.snapshot();
    ++snapshots;
    for (std::size_t k = 0; k < held.size(); ++k) {
      const TraceEvent& e = held[k];
      const auto t = static_cast<std::int64_t>(e.index);
      const bool whole = e.t_ns == t * 1000 &&
                         e.dur_ns == static_cast<std::int64_t>(mix(e.index) % 1000) &&
                         e.arg == static_cast<std::int64_t>(mix(e.index + 1) >> 1) &&
                         std::string_view(e.name) == "stage";
      const bool ordered = k == 0 || held[k - 1].index < e.index;
      bad += whole && ordered ? 0U : 1U;
    }
  }
  writer.join();
  EXPECT_EQ(bad, 0U);
  EXPECT_GT(snapshots, 0U);
  const auto last = trace.snapshot();
  ASSERT_EQ(last.size(), 512U) << "quiescent: the whole ring is readable";
  EXPECT_EQ(last.back().index, events - 1);
  EXPECT_EQ(trace.overwritten(), events - 512);
}

// Checks each formatted line "seq=N check=M" against the checksum and counts lines in order.
class CheckingSink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  std::uint64_t lines = 0;
  std::uint64_t bad = 0;
  std::uint64_t drop_reports = 0;
  std::uint64_t last_seq = 0;

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    const std::string text(msg.payload.data(), msg.payload.size());
    std::uint64_t seq = 0;
    std::uint64_t check = 0;
    if (std::sscanf(text.c_str(), "[rt] seq=%" SCNu64 " check=%" SCNu64, &seq, &check) == 2) {
      ++lines;
      bad += (check == (mix(seq) >> 1) && seq > last_seq) ? 0U : 1U;
      last_seq = seq;
    } else if (text.find("dropped") != std::string::npos) {
      ++drop_reports;
    } else {
      ++bad;
    }
  }
  void flush_() override {}
};

TEST(EventLogStress, RecordsArriveWholeInOrderAndDropsAreCountedExactly) {
  const std::uint64_t records = 200'000 * kScale;
  constexpr std::uint32_t kEvent = 7;
  EventCatalog catalog;
  ASSERT_TRUE(catalog.add(kEvent, spdlog::level::info, "seq={} check={}", "uu"));
  auto sink = std::make_shared<CheckingSink>();
  auto logger = std::make_shared<spdlog::logger>("stress", sink);
  EventLog log(256);
  EventDrain drain(catalog, logger);
  drain.add_source("rt", log);
  std::atomic<bool> done{false};
  std::uint64_t accepted = 0;
  std::thread rt_thread([&] {
    for (std::uint64_t seq = 1; seq <= records; ++seq) {
      accepted += log.log(kEvent, 0, seq, mix(seq) >> 1) ? 1U : 0U;
    }
    done.store(true, std::memory_order_release);
  });
  while (!done.load(std::memory_order_acquire)) {
    drain.drain();
    std::this_thread::yield();
  }
  rt_thread.join();
  drain.drain();
  EXPECT_EQ(sink->bad, 0U);
  EXPECT_EQ(sink->lines, accepted) << "every accepted record formatted once";
  EXPECT_EQ(accepted + log.dropped(), records) << "every rejected record counted";
  EXPECT_EQ(drain.dropped_reported(), log.dropped());
  EXPECT_EQ(sink->drop_reports > 0, log.dropped() > 0);
}

}  // namespace
}  // namespace fbpf::core::rt
