// LatencyHistogram: log-linear buckets of nanosecond durations (the HdrHistogram idea,
// docs/realtime.md §7) in fixed memory, with O(1) lock-free recording, merging and percentiles.
//
// Buckets: values below 2^kSubBucketBits (128 ns) are exact; above, every power of two is split
// into 64 equal buckets, so a reported value is at most 1/64 (1.6 %) above the true one. Values
// up to 2^kMaxExponent ns (137 s) have their own bucket; larger ones land in the last bucket
// (max() stays exact). 2048 buckets of 8 bytes: 16 KiB.
//
// Thread context: one histogram per recording thread. record() and reset() only from that
// (owner) thread; it is a relaxed load and store per word (Counter), no read-modify-write. Any
// other thread may read it at any time (summary, quantile, merge_from into its own histogram) and
// gets a snapshot in which each counter is exact but the set may be a few records apart;
// percentiles use the bucket totals, so they stay self-consistent. No call allocates, locks or
// throws.
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "core/rt/counter.hpp"

namespace fbpf::core::rt {

struct LatencySummary {
  std::uint64_t count = 0;
  std::int64_t min_ns = 0;  // 0 when empty
  std::int64_t p50_ns = 0;
  std::int64_t p90_ns = 0;
  std::int64_t p99_ns = 0;
  std::int64_t p999_ns = 0;
  std::int64_t max_ns = 0;
  double mean_ns = 0.0;
};

class LatencyHistogram {
 public:
  static constexpr int kSubBucketBits = 7;
  static constexpr int kMaxExponent = 37;
  static constexpr std::size_t kHalfSubBuckets = std::size_t{1} << (kSubBucketBits - 1);
  static constexpr std::size_t kBucketCount =
      static_cast<std::size_t>(kMaxExponent - kSubBucketBits + 2) * kHalfSubBuckets;

  LatencyHistogram() { reset(); }

  // Owner thread: counts one duration; negative values count as 0.
  void record(std::int64_t value_ns) noexcept {
    const std::uint64_t value = value_ns < 0 ? 0U : static_cast<std::uint64_t>(value_ns);
    counts_[bucket_of(value)].add();
    count_.add();
    sum_ns_.add(value);
    if (value < min_ns_.load(std::memory_order_relaxed)) {
      min_ns_.store(value, std::memory_order_relaxed);
    }
    if (value > max_ns_.load(std::memory_order_relaxed)) {
      max_ns_.store(value, std::memory_order_relaxed);
    }
  }

  // Owner thread: empties the histogram.
  void reset() noexcept;

  // Owner thread of *this (any thread for `other`): adds other's counts to this histogram.
  void merge_from(const LatencyHistogram& other) noexcept;

  [[nodiscard]] std::uint64_t count() const noexcept { return count_.load(); }
  // The smallest value v such that a fraction >= q (0..1) of the records are <= v, to within
  // one bucket (the bucket's upper edge, capped by max). 0 when empty.
  [[nodiscard]] std::int64_t quantile_ns(double q) const noexcept;
  [[nodiscard]] LatencySummary summary() const noexcept;

  // Bucket arithmetic, public for tests: the bucket holding `value_ns` and the range of values
  // a bucket holds.
  [[nodiscard]] static constexpr std::size_t bucket_of(std::uint64_t value_ns) noexcept {
    if (value_ns < (std::uint64_t{1} << kSubBucketBits)) {
      return static_cast<std::size_t>(value_ns);
    }
    const int msb = static_cast<int>(std::bit_width(value_ns)) - 1;
    if (msb > kMaxExponent - 1) {
      return kBucketCount - 1;
    }
    const int shift = msb - (kSubBucketBits - 1);
    return static_cast<std::size_t>(shift) * kHalfSubBuckets +
           static_cast<std::size_t>(value_ns >> shift);
  }
  [[nodiscard]] static constexpr std::uint64_t bucket_lowest(std::size_t bucket) noexcept {
    if (bucket < (std::size_t{1} << kSubBucketBits)) {
      return bucket;
    }
    const std::size_t shift = bucket / kHalfSubBuckets - 1;
    const std::uint64_t mantissa = bucket % kHalfSubBuckets + kHalfSubBuckets;
    return mantissa << shift;
  }
  [[nodiscard]] static constexpr std::uint64_t bucket_highest(std::size_t bucket) noexcept {
    if (bucket + 1 >= kBucketCount) {
      return std::numeric_limits<std::uint64_t>::max();
    }
    return bucket_lowest(bucket + 1) - 1;
  }

 private:
  std::array<Counter, kBucketCount> counts_;
  Counter count_;
  Counter sum_ns_;
  std::atomic<std::uint64_t> min_ns_{std::numeric_limits<std::uint64_t>::max()};
  std::atomic<std::uint64_t> max_ns_{0};
};

}  // namespace fbpf::core::rt
