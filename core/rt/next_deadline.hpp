// The overrun policy of a periodic loop (drivers/platform/periodic_loop.hpp runs the loop), as a
// pure function tested exactly (docs/realtime.md §3, §7).
//
// An overrun is a cycle whose body finishes at or after the next deadline.
//   kSkip (the default): the missed grid points are skipped, counted in `skipped_periods`, and
//     the loop sleeps until the first grid point after now. The grid's phase is kept and no
//     burst of late cycles follows a stall: for a control loop, running stale ticks back to
//     back is worse than skipping them, since each tick uses the newest state anyway.
//   kCatchUp: the next deadlines stay on the grid although they are past, so the loop runs
//     back to back until it has caught up (for loops that must run once per period, e.g. an
//     integrator paced by a counter). A late cycle's wake-up latency includes the lateness.
//
// Thread context: any; no allocation, no lock.
#pragma once

#include <cstdint>

namespace fbpf::core::rt {

enum class OverrunPolicy : std::uint8_t { kSkip, kCatchUp };

// The next deadline after a cycle due at `deadline_ns` whose body finished at `now_ns`.
struct NextDeadline {
  std::int64_t deadline_ns = 0;
  bool overrun = false;
  std::uint64_t skipped_periods = 0;
};
[[nodiscard]] constexpr NextDeadline next_deadline(std::int64_t deadline_ns, std::int64_t now_ns,
                                                   std::int64_t period_ns,
                                                   OverrunPolicy policy) noexcept {
  NextDeadline next{deadline_ns + period_ns, false, 0};
  if (now_ns < next.deadline_ns) {
    return next;
  }
  next.overrun = true;
  if (policy == OverrunPolicy::kSkip) {
    // The first grid point strictly after now.
    const std::int64_t periods_late = (now_ns - next.deadline_ns) / period_ns + 1;
    next.deadline_ns += periods_late * period_ns;
    next.skipped_periods = static_cast<std::uint64_t>(periods_late);
  }
  return next;
}

}  // namespace fbpf::core::rt
