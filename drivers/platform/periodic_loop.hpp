// PeriodicLoop: runs a body on an absolute-time grid with clock_nanosleep(CLOCK_MONOTONIC,
// TIMER_ABSTIME), so that sleep errors never accumulate, and measures itself as cyclictest does:
// every cycle's wake-up latency (wake time - deadline) and the body's run time go into latency
// histograms; overruns are counted (docs/realtime.md §3, §7).
//
// The overrun policy (kSkip, the default, or kCatchUp) is core/rt/next_deadline.hpp's.
//
// Thread context: run() on the loop's own thread; stats(), wake_latency() and work_time() from
// any thread while it runs (relaxed snapshots). No allocation, lock or exception inside run();
// its only blocking call is the clock_nanosleep.
#pragma once

#include <cstdint>
#include <stop_token>

#include "core/common/units.hpp"
#include "core/rt/counter.hpp"
#include "core/rt/latency_histogram.hpp"
#include "core/rt/next_deadline.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::platform {

using core::rt::OverrunPolicy;

struct PeriodicLoopOptions {
  std::int64_t period_ns = 10 * core::kNsPerMs;  // 100 Hz
  OverrunPolicy on_overrun = OverrunPolicy::kSkip;
};

// One cycle, as the body sees it.
struct Tick {
  std::uint64_t cycle = 0;       // 0, 1, 2, ... (skipped grid points are not cycles)
  std::int64_t deadline_ns = 0;  // the grid point this cycle was due at
  std::int64_t wake_ns = 0;      // when the loop woke for it
  [[nodiscard]] std::int64_t latency_ns() const { return wake_ns - deadline_ns; }
};

struct LoopStats {
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;         // cycles whose body finished at or after the next deadline
  std::uint64_t skipped_periods = 0;  // grid points skipped between cycles that ran (kSkip)
};

class PeriodicLoop {
 public:
  explicit PeriodicLoop(PeriodicLoopOptions options) : options_(options) {}

  // Runs body(const Tick&) -> bool once per period, the first deadline one period from now,
  // until the body returns false or `stop` is requested (checked once per cycle, so stopping
  // takes up to one period). The body must obey the RT rules.
  template <class Body>
  void run(const std::stop_token& stop, Body&& body) {
    std::int64_t deadline_ns = now_ns() + options_.period_ns;
    std::uint64_t skipped_before_next = 0;  // counted once the next cycle runs
    for (std::uint64_t cycle = 0; !stop.stop_requested(); ++cycle) {
      sleep_until_ns(deadline_ns);
      const Tick tick{cycle, deadline_ns, now_ns()};
      wake_latency_.record(tick.latency_ns());
      skipped_periods_.add(skipped_before_next);
      const bool keep_going = body(tick);
      const std::int64_t done_ns = now_ns();
      work_time_.record(done_ns - tick.wake_ns);
      const core::rt::NextDeadline next =
          core::rt::next_deadline(deadline_ns, done_ns, options_.period_ns, options_.on_overrun);
      cycles_.add();
      if (next.overrun) {
        overruns_.add();
      }
      skipped_before_next = next.skipped_periods;
      deadline_ns = next.deadline_ns;
      if (!keep_going) {
        break;
      }
    }
  }

  [[nodiscard]] LoopStats stats() const noexcept {
    return {cycles_.load(), overruns_.load(), skipped_periods_.load()};
  }
  [[nodiscard]] const core::rt::LatencyHistogram& wake_latency() const noexcept {
    return wake_latency_;
  }
  [[nodiscard]] const core::rt::LatencyHistogram& work_time() const noexcept { return work_time_; }
  [[nodiscard]] const PeriodicLoopOptions& options() const noexcept { return options_; }

 private:
  PeriodicLoopOptions options_;
  core::rt::LatencyHistogram wake_latency_;
  core::rt::LatencyHistogram work_time_;
  core::rt::Counter cycles_;
  core::rt::Counter overruns_;
  core::rt::Counter skipped_periods_;
};

}  // namespace fbpf::drivers::platform
