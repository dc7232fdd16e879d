// SessionHistogram: a LatencyHistogram that its owner empties when a shared session counter
// moves, so that another thread can start a fresh measurement (a profile session,
// docs/profiling.md) without touching the owner's histogram (LatencyHistogram::reset() is the
// owner's alone).
//
// Thread context: bind() before the owner starts; record() on the owner thread only (one acquire
// load more than LatencyHistogram::record()); of_session() from any thread, which sees the
// histogram only once the owner has recorded in that session (before that, nothing: empty).
// No call allocates, locks or throws.
#pragma once

#include <atomic>
#include <cstdint>

#include "core/rt/latency_histogram.hpp"

namespace fbpf::core::rt {

class SessionHistogram {
 public:
  // The session counter this histogram follows; nullptr (the default) is session 0 for ever.
  void bind(const std::atomic<std::uint64_t>* session) noexcept { session_ = session; }

  // Owner thread: one duration in the current session (emptying what an earlier one left).
  void record(std::int64_t value_ns) noexcept {
    const std::uint64_t s = session_ != nullptr ? session_->load(std::memory_order_acquire) : 0;
    if (s != seen_.load(std::memory_order_relaxed)) {
      histogram_.reset();
      // Release: a reader that sees session s finds the reset done.
      seen_.store(s, std::memory_order_release);
    }
    histogram_.record(value_ns);
  }

  // Any thread: the histogram when it holds session `session`'s records, else nullptr (the
  // owner has recorded nothing in it yet).
  [[nodiscard]] const LatencyHistogram* of_session(std::uint64_t session) const noexcept {
    return seen_.load(std::memory_order_acquire) == session ? &histogram_ : nullptr;
  }

 private:
  const std::atomic<std::uint64_t>* session_ = nullptr;
  std::atomic<std::uint64_t> seen_{0};
  LatencyHistogram histogram_;
};

}  // namespace fbpf::core::rt
