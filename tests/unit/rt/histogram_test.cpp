// LatencyHistogram: bucket arithmetic, percentiles against exact ones, merge.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/rt/latency_histogram.hpp"
#include "core/rt/session_histogram.hpp"

namespace {

using fbpf::core::rt::LatencyHistogram;

TEST(LatencyHistogram, BucketsTileTheRangeWithoutGapsOrOverlaps) {
  std::uint64_t expected_lowest = 0;
  for (std::size_t b = 0; b + 1 < LatencyHistogram::kBucketCount; ++b) {
    ASSERT_EQ(LatencyHistogram::bucket_lowest(b), expected_lowest) << "bucket " << b;
    const std::uint64_t highest = LatencyHistogram::bucket_highest(b);
    ASSERT_GE(highest, expected_lowest);
    ASSERT_EQ(LatencyHistogram::bucket_of(expected_lowest), b);
    ASSERT_EQ(LatencyHistogram::bucket_of(highest), b);
    expected_lowest = highest + 1;
  }
  EXPECT_EQ(LatencyHistogram::bucket_of(std::uint64_t{1} << 40), LatencyHistogram::kBucketCount - 1)
      << "huge values land in the last bucket";
}

TEST(LatencyHistogram, SmallValuesExactLargeOnesWithinOneSixtyFourth) {
  for (std::uint64_t v = 0; v < 128; ++v) {
    const auto b = LatencyHistogram::bucket_of(v);
    EXPECT_EQ(LatencyHistogram::bucket_lowest(b), v);
    EXPECT_EQ(LatencyHistogram::bucket_highest(b), v);
  }
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t v = 128 + rng() % (std::uint64_t{1} << 36);
    const auto b = LatencyHistogram::bucket_of(v);
    const double width = static_cast<double>(LatencyHistogram::bucket_highest(b) -
                                             LatencyHistogram::bucket_lowest(b) + 1);
    ASSERT_LE(width / static_cast<double>(v), 1.0 / 64.0 + 1e-12) << v;
  }
}

TEST(LatencyHistogram, EmptyIsAllZero) {
  LatencyHistogram h;
  const auto s = h.summary();
  EXPECT_EQ(s.count, 0U);
  EXPECT_EQ(s.p99_ns, 0);
  EXPECT_EQ(s.max_ns, 0);
  EXPECT_EQ(h.quantile_ns(0.5), 0);
}

TEST(LatencyHistogram, PercentilesMatchSortedSamplesWithinOneBucket) {
  LatencyHistogram h;
  std::mt19937_64 rng(11);
  std::lognormal_distribution<double> latency(std::log(20'000.0), 1.0);  // ~20 µs, long tail
  std::vector<std::int64_t> samples(50'000);
  for (auto& s : samples) {
    s = static_cast<std::int64_t>(latency(rng));
    h.record(s);
  }
  std::sort(samples.begin(), samples.end());
  for (double q : {0.5, 0.9, 0.99, 0.999, 1.0}) {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(samples.size())));
    const std::int64_t exact = samples[rank - 1];
    const std::int64_t got = h.quantile_ns(q);
    EXPECT_GE(got, exact) << q;
    EXPECT_LE(static_cast<double>(got), static_cast<double>(exact) * (1.0 + 1.0 / 64.0) + 1.0) << q;
  }
  const auto s = h.summary();
  EXPECT_EQ(s.count, samples.size());
  EXPECT_EQ(s.min_ns, samples.front());
  EXPECT_EQ(s.max_ns, samples.back());
  EXPECT_EQ(s.p99_ns, h.quantile_ns(0.99));
  double sum = 0;
  for (auto v : samples) {
    sum += static_cast<double>(v);
  }
  EXPECT_NEAR(s.mean_ns, sum / static_cast<double>(samples.size()), 1e-6 * s.mean_ns);
}

TEST(LatencyHistogram, NegativeValuesCountAsZero) {
  LatencyHistogram h;
  h.record(-5);
  EXPECT_EQ(h.summary().min_ns, 0);
  EXPECT_EQ(h.count(), 1U);
}

TEST(LatencyHistogram, MergeEqualsRecordingEverythingInOne) {
  LatencyHistogram a;
  LatencyHistogram b;
  LatencyHistogram all;
  for (std::int64_t v = 1; v < 200'000; v += 7) {
    (v % 3 == 0 ? a : b).record(v);
    all.record(v);
  }
  LatencyHistogram merged;
  merged.merge_from(a);
  merged.merge_from(b);
  const auto m = merged.summary();
  const auto e = all.summary();
  EXPECT_EQ(m.count, e.count);
  EXPECT_EQ(m.min_ns, e.min_ns);
  EXPECT_EQ(m.max_ns, e.max_ns);
  EXPECT_EQ(m.p50_ns, e.p50_ns);
  EXPECT_EQ(m.p999_ns, e.p999_ns);
  EXPECT_DOUBLE_EQ(m.mean_ns, e.mean_ns);
  merged.reset();
  EXPECT_EQ(merged.count(), 0U);
}

TEST(SessionHistogram, ANewSessionStartsEmptyAndOnlyOnceTheOwnerRecords) {
  std::atomic<std::uint64_t> session{0};
  fbpf::core::rt::SessionHistogram h;
  h.bind(&session);
  h.record(1000);
  h.record(2000);
  ASSERT_NE(h.of_session(0), nullptr);
  EXPECT_EQ(h.of_session(0)->count(), 2U);
  session.store(1);
  EXPECT_EQ(h.of_session(1), nullptr);  // the owner has not seen session 1 yet
  h.record(5000);
  ASSERT_NE(h.of_session(1), nullptr);
  EXPECT_EQ(h.of_session(1)->count(), 1U);
  EXPECT_EQ(h.of_session(1)->summary().max_ns, 5000);
  EXPECT_EQ(h.of_session(0), nullptr);
}

TEST(SessionHistogram, UnboundIsOneSessionForEver) {
  fbpf::core::rt::SessionHistogram h;
  h.record(10);
  h.record(20);
  ASSERT_NE(h.of_session(0), nullptr);
  EXPECT_EQ(h.of_session(0)->count(), 2U);
}

}  // namespace
