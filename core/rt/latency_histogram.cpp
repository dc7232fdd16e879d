#include "core/rt/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace fbpf::core::rt {

void LatencyHistogram::reset() noexcept {
  for (auto& bucket : counts_) {
    bucket.reset();
  }
  count_.reset();
  sum_ns_.reset();
  min_ns_.store(std::numeric_limits<std::uint64_t>::max(), std::memory_order_relaxed);
  max_ns_.store(0, std::memory_order_relaxed);
}

void LatencyHistogram::merge_from(const LatencyHistogram& other) noexcept {
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < kBucketCount; ++i) {
    const std::uint64_t n = other.counts_[i].load();
    counts_[i].add(n);
    total += n;
  }
  // The bucket total, not other.count_: the snapshot's buckets are what percentiles see.
  count_.add(total);
  sum_ns_.add(other.sum_ns_.load());
  const std::uint64_t other_min = other.min_ns_.load(std::memory_order_relaxed);
  const std::uint64_t other_max = other.max_ns_.load(std::memory_order_relaxed);
  if (other_min < min_ns_.load(std::memory_order_relaxed)) {
    min_ns_.store(other_min, std::memory_order_relaxed);
  }
  if (other_max > max_ns_.load(std::memory_order_relaxed)) {
    max_ns_.store(other_max, std::memory_order_relaxed);
  }
}

std::int64_t LatencyHistogram::quantile_ns(double q) const noexcept {
  std::uint64_t total = 0;
  for (const auto& bucket : counts_) {
    total += bucket.load();
  }
  if (total == 0) {
    return 0;
  }
  const double clamped = std::clamp(q, 0.0, 1.0);
  // The rank of the wanted record, 1-based: ceil(q * total), at least the first record.
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(clamped * static_cast<double>(total))));
  const std::uint64_t max_value = max_ns_.load(std::memory_order_relaxed);
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBucketCount; ++i) {
    seen += counts_[i].load();
    if (seen >= rank) {
      return static_cast<std::int64_t>(std::min(bucket_highest(i), max_value));
    }
  }
  return static_cast<std::int64_t>(max_value);
}

LatencySummary LatencyHistogram::summary() const noexcept {
  LatencySummary s;
  s.count = count();
  if (s.count == 0) {
    return s;
  }
  s.min_ns = static_cast<std::int64_t>(min_ns_.load(std::memory_order_relaxed));
  s.max_ns = static_cast<std::int64_t>(max_ns_.load(std::memory_order_relaxed));
  s.p50_ns = quantile_ns(0.50);
  s.p90_ns = quantile_ns(0.90);
  s.p99_ns = quantile_ns(0.99);
  s.p999_ns = quantile_ns(0.999);
  s.mean_ns = static_cast<double>(sum_ns_.load()) / static_cast<double>(s.count);
  return s;
}

}  // namespace fbpf::core::rt
