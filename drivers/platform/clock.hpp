// The one clock of fbpf: CLOCK_MONOTONIC in int64 nanoseconds (`t_ns`), the clock V4L2 buffer
// timestamps use too (docs/realtime.md §7). Every driver, tool and the daemon read it here; core
// never does (it is handed times). Thread context: any; no allocation, no lock; now_ns() goes
// through the vDSO (tens of ns), sleep_until_ns() is the caller's own wait.
#pragma once

#include <cerrno>
#include <cstdint>
#include <ctime>

#include "core/common/units.hpp"
#include "core/rt/timespec.hpp"

namespace fbpf::drivers::platform {

[[nodiscard]] inline std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * core::kNsPerS + ts.tv_nsec;
}

// Sleeps until CLOCK_MONOTONIC reaches t_ns (clock_nanosleep with TIMER_ABSTIME, so errors do
// not accumulate), resuming after signals. Returns at once when t_ns is past.
inline void sleep_until_ns(std::int64_t t_ns) noexcept {
  const timespec deadline = core::rt::to_timespec(t_ns);
  // EINTR: a signal woke us early; sleep again towards the same absolute deadline. The only other
  // error, EINVAL, cannot happen for a normalised timespec on CLOCK_MONOTONIC.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

// This thread's CPU time (CLOCK_THREAD_CPUTIME_ID) in nanoseconds: what work costs when the
// shared machine's other load is set aside (benchmarks, experiment trials).
[[nodiscard]] inline std::int64_t thread_cpu_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * core::kNsPerS + ts.tv_nsec;
}

// Sleeps for `ns` from now (an absolute deadline underneath, so EINTR does not lengthen it).
inline void sleep_for_ns(std::int64_t ns) noexcept {
  sleep_until_ns(now_ns() + ns);
}

}  // namespace fbpf::drivers::platform
