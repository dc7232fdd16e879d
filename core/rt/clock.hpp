// The one clock of fbpf: CLOCK_MONOTONIC in int64 nanoseconds (`t_ns`), the clock V4L2 buffer
// timestamps use too (docs/realtime.md §7). Thread context: any; no allocation, no lock; now_ns()
// goes through the vDSO (tens of ns), sleep_until_ns() is the caller's own wait.
#pragma once

#include <cerrno>
#include <cstdint>
#include <ctime>

#include "core/common/units.hpp"

namespace fbpf::core::rt {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;

[[nodiscard]] inline std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

[[nodiscard]] inline timespec to_timespec(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  return ts;
}

// Sleeps until CLOCK_MONOTONIC reaches t_ns (clock_nanosleep with TIMER_ABSTIME, so errors do
// not accumulate), resuming after signals. Returns at once when t_ns is past.
inline void sleep_until_ns(std::int64_t t_ns) noexcept {
  const timespec deadline = to_timespec(t_ns);
  // EINTR: a signal woke us early; sleep again towards the same absolute deadline. The only other
  // error, EINVAL, cannot happen for a normalised timespec on CLOCK_MONOTONIC.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

}  // namespace fbpf::core::rt
