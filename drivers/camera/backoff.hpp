// Exponential back-off for reopening a lost source: first retry `min_ms` after the loss, then
// doubling up to `max_ms`, reset by a success. Time is an argument.
// Thread context: thread-bound (the capture thread).
#pragma once

#include <algorithm>
#include <cstdint>

#include "core/common/units.hpp"

namespace fbpf::drivers::camera {

class Backoff {
 public:
  void configure(std::int64_t min_ms, std::int64_t max_ms) noexcept {
    min_ms_ = min_ms;
    max_ms_ = max_ms;
    delay_ms_ = min_ms;
  }
  // The source was lost at `now_ns`: the first attempt is due min_ms later.
  void lost(std::int64_t now_ns) noexcept {
    delay_ms_ = min_ms_;
    due_ns_ = now_ns + delay_ms_ * core::kNsPerMs;
  }
  // An attempt at `now_ns` failed: wait twice as long (up to max_ms).
  void failed(std::int64_t now_ns) noexcept {
    delay_ms_ = std::min(delay_ms_ * 2, max_ms_);
    due_ns_ = now_ns + delay_ms_ * core::kNsPerMs;
  }
  [[nodiscard]] bool due(std::int64_t now_ns) const noexcept { return now_ns >= due_ns_; }
  [[nodiscard]] std::int64_t due_ns() const noexcept { return due_ns_; }
  [[nodiscard]] std::int64_t delay_ms() const noexcept { return delay_ms_; }

 private:
  std::int64_t min_ms_ = 100;
  std::int64_t max_ms_ = 5000;
  std::int64_t delay_ms_ = 100;
  std::int64_t due_ns_ = 0;
};

}  // namespace fbpf::drivers::camera
