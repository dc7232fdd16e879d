// Counter: a 64-bit count that one thread increments and any thread reads (drops, overruns,
// histogram buckets). With a single writer an increment needs no read-modify-write: a relaxed
// load and store, which costs no locked instruction. Thread context: add() and reset() from the
// owning thread only; load() from any thread (a relaxed snapshot: no ordering with other data).
#pragma once

#include <atomic>
#include <cstdint>

namespace fbpf::core::rt {

class Counter {
 public:
  void add(std::uint64_t by = 1) noexcept {
    value_.store(value_.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
  }
  void reset(std::uint64_t to = 0) noexcept { value_.store(to, std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t load() const noexcept {
    return value_.load(std::memory_order_relaxed);
  }

 private:
  std::atomic<std::uint64_t> value_{0};
};

}  // namespace fbpf::core::rt
