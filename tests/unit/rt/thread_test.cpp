// RT thread helper, memory locking and the periodic loop. Privileged paths run where this
// machine permits them and skip with the reason where it does not; the fallback paths run in a
// forked child that drops the privileges first, so the test process itself keeps them.
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/rt/next_deadline.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/periodic_loop.hpp"
#include "drivers/platform/rt_thread.hpp"
#include "tests/support/sanitizers.hpp"
#include "tests/unit/rt/unprivileged.hpp"

namespace {

using fbpf::core::kNsPerMs;
using fbpf::core::rt::next_deadline;
using fbpf::core::rt::OverrunPolicy;
using fbpf::drivers::platform::classify_sched_error;
using fbpf::drivers::platform::has_capability;
using fbpf::drivers::platform::lock_memory;
using fbpf::drivers::platform::memory_lock_is_safe;
using fbpf::drivers::platform::MemoryLockOutcome;
using fbpf::drivers::platform::PeriodicLoop;
using fbpf::drivers::platform::RtThread;
using fbpf::drivers::platform::SchedOutcome;
using fbpf::drivers::platform::Tick;

using fbpf::test::drop_capability;
using fbpf::test::in_child;
using fbpf::test::kAddressSanitizer;
using fbpf::test::kSkipExit;
using fbpf::test::set_limit;

constexpr int kTestPriority = 10;

std::uint64_t rtprio_limit() {
  rlimit limit{};
  getrlimit(RLIMIT_RTPRIO, &limit);
  return limit.rlim_cur;
}

TEST(RtThread, ClassifiesWhySchedFifoWasRefused) {
  EXPECT_EQ(classify_sched_error(0, 80, 0, false), SchedOutcome::kRealtime);
  EXPECT_EQ(classify_sched_error(EPERM, 80, 0, false), SchedOutcome::kRlimitRtprio);
  EXPECT_EQ(classify_sched_error(EPERM, 80, 79, false), SchedOutcome::kRlimitRtprio);
  EXPECT_EQ(classify_sched_error(EPERM, 80, 80, false), SchedOutcome::kPermissionDenied)
      << "the limit allows it: something else (a cgroup) refused";
  EXPECT_EQ(classify_sched_error(EPERM, 80, 0, true), SchedOutcome::kPermissionDenied);
  EXPECT_EQ(classify_sched_error(EINVAL, 100, 0, true), SchedOutcome::kFailed);
}

TEST(RtThread, NormalPriorityThreadIsNamedPrefaultedAndStops) {
  std::atomic<bool> ran{false};
  std::string seen_name;
  auto thread = RtThread::start({.name = "fbpf-a-very-long-thread-name", .fifo_priority = 0},
                                [&](const std::stop_token& stop) {
                                  char name[32] = {};
                                  pthread_getname_np(pthread_self(), name, sizeof name);
                                  seen_name = name;
                                  ran.store(true, std::memory_order_release);
                                  while (!stop.stop_requested()) {
                                    std::this_thread::sleep_for(std::chrono::milliseconds(1));
                                  }
                                });
  ASSERT_TRUE(thread.has_value()) << thread.error().message;
  const auto& report = thread->report();
  EXPECT_EQ(report.sched, SchedOutcome::kNotRequested);
  EXPECT_EQ(report.policy, SCHED_OTHER);
  EXPECT_FALSE(report.realtime());
  EXPECT_GT(report.prefaulted_stack_bytes, 0U);
  EXPECT_NE(report.describe().find("SCHED_OTHER"), std::string::npos) << report.describe();
  thread->request_stop();
  thread->join();
  EXPECT_TRUE(ran.load(std::memory_order_acquire));
  EXPECT_EQ(seen_name, "fbpf-a-very-lon") << "cut to the kernel's 15 characters";
  EXPECT_FALSE(thread->joinable());
}

TEST(RtThread, SchedFifoWhereThisMachinePermitsIt) {
  if (!has_capability(CAP_SYS_NICE) && rtprio_limit() < kTestPriority) {
    GTEST_SKIP() << "SCHED_FIFO not permitted here: no CAP_SYS_NICE and RLIMIT_RTPRIO "
                 << rtprio_limit() << " < " << kTestPriority;
  }
  std::atomic<int> policy{-1};
  auto thread = RtThread::start({.name = "fbpf-fifo", .fifo_priority = kTestPriority},
                                [&](const std::stop_token&) { policy = sched_getscheduler(0); });
  ASSERT_TRUE(thread.has_value());
  thread->join();
  EXPECT_EQ(policy.load(), SCHED_FIFO);
  EXPECT_TRUE(thread->report().realtime());
  EXPECT_EQ(thread->report().priority, kTestPriority);
  EXPECT_NE(thread->report().describe().find("SCHED_FIFO 10"), std::string::npos);
}

TEST(RtThread, PriorityZeroIsSchedOtherEvenWhenStartedFromAnRtThread) {
  if (!has_capability(CAP_SYS_NICE) && rtprio_limit() < kTestPriority) {
    GTEST_SKIP() << "no SCHED_FIFO here to start from";
  }
  std::atomic<int> inner_policy{-1};
  auto outer = RtThread::start(
      {.name = "fbpf-outer", .fifo_priority = kTestPriority}, [&](const std::stop_token&) {
        auto inner = RtThread::start({.name = "fbpf-inner"}, [&](const std::stop_token&) {
          inner_policy = sched_getscheduler(0);
        });
        static_cast<void>(inner);
      });
  ASSERT_TRUE(outer.has_value());
  outer->join();
  EXPECT_TRUE(outer->report().realtime());
  EXPECT_EQ(inner_policy.load(), SCHED_OTHER) << "not inherited from the creator";
}

TEST(RtThread, FallsBackToNormalPriorityAndSaysRlimitRtprio) {
  const int code = in_child([] {
    // Unprivileged as CI runs: no CAP_SYS_NICE, RLIMIT_RTPRIO 0.
    if ((has_capability(CAP_SYS_NICE) && !drop_capability(CAP_SYS_NICE)) ||
        !set_limit(RLIMIT_RTPRIO, 0)) {
      return kSkipExit;
    }
    std::atomic<int> policy{-1};
    auto thread = RtThread::start({.name = "fbpf-fallback", .fifo_priority = kTestPriority},
                                  [&](const std::stop_token&) { policy = sched_getscheduler(0); });
    if (!thread) {
      return 1;
    }
    thread->join();
    const auto& r = thread->report();
    if (r.sched != SchedOutcome::kRlimitRtprio || r.realtime() || r.sched_errno != EPERM) {
      return 2;
    }
    if (policy.load() != SCHED_OTHER || r.policy != SCHED_OTHER) {
      return 3;  // the body still ran, at normal priority
    }
    const std::string text = r.describe();
    if (text.find("RLIMIT_RTPRIO 0") == std::string::npos ||
        text.find("no CAP_SYS_NICE") == std::string::npos) {
      return 4;
    }
    return 0;
  });
  if (code == kSkipExit) {
    GTEST_SKIP() << "cannot drop CAP_SYS_NICE or lower RLIMIT_RTPRIO in a child here";
  }
  EXPECT_EQ(code, 0) << "1 start failed, 2 wrong outcome, 3 wrong policy, 4 wrong description";
}

TEST(RtThread, PinsToACpuAndReportsAnImpossibleOne) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  sched_getaffinity(0, sizeof allowed, &allowed);
  if (!CPU_ISSET(0, &allowed)) {
    GTEST_SKIP() << "CPU 0 is not in this process's affinity mask";
  }
  std::atomic<int> cpu{-1};
  auto pinned = RtThread::start({.name = "fbpf-pin", .cpu = 0},
                                [&](const std::stop_token&) { cpu = sched_getcpu(); });
  ASSERT_TRUE(pinned.has_value());
  pinned->join();
  EXPECT_TRUE(pinned->report().pinned);
  EXPECT_EQ(cpu.load(), 0);

  std::atomic<bool> ran{false};
  auto unpinned = RtThread::start({.name = "fbpf-nopin", .cpu = 100000},
                                  [&](const std::stop_token&) { ran = true; });
  ASSERT_TRUE(unpinned.has_value());
  unpinned->join();
  EXPECT_FALSE(unpinned->report().pinned);
  EXPECT_EQ(unpinned->report().affinity_errno, EINVAL);
  EXPECT_TRUE(ran.load()) << "runs anyway";
  EXPECT_NE(unpinned->report().describe().find("not pinned"), std::string::npos);
}

TEST(MemoryLock, SafeOnlyWithTheCapabilityOrNoLimit) {
  EXPECT_TRUE(memory_lock_is_safe(true, 8192 * 1024));
  EXPECT_TRUE(memory_lock_is_safe(false, UINT64_MAX));
  EXPECT_FALSE(memory_lock_is_safe(false, 8192 * 1024));
  EXPECT_FALSE(memory_lock_is_safe(false, 0));
}

TEST(MemoryLock, LocksWithCapIpcLock) {
  if (kAddressSanitizer) {
    GTEST_SKIP() << "mlockall(MCL_FUTURE) would try to lock ASan's shadow memory";
  }
  if (!has_capability(CAP_IPC_LOCK)) {
    GTEST_SKIP() << "no CAP_IPC_LOCK here";
  }
  const int code = in_child([] {
    const auto report = lock_memory();
    if (report.outcome != MemoryLockOutcome::kLocked || !report.has_cap_ipc_lock) {
      return 1;
    }
    // Allocating and starting a thread still work after locking (the trap of §3 avoided).
    std::vector<char> big(64 << 20, 1);
    auto thread = RtThread::start({.name = "after-lock"}, [](const std::stop_token&) {});
    return thread.has_value() && big[1000] == 1 ? 0 : 2;
  });
  EXPECT_EQ(code, 0);
}

TEST(MemoryLock, SkipsUnderAFiniteLimitWithoutTheCapability) {
  const int code = in_child([] {
    if ((has_capability(CAP_IPC_LOCK) && !drop_capability(CAP_IPC_LOCK)) ||
        !set_limit(RLIMIT_MEMLOCK, 64 * 1024)) {
      return kSkipExit;
    }
    const auto report = lock_memory();
    if (report.outcome != MemoryLockOutcome::kSkippedLimit || report.locked()) {
      return 1;
    }
    if (report.rlimit_memlock_bytes != 64 * 1024 ||
        report.describe().find("RLIMIT_MEMLOCK 64 KiB") == std::string::npos) {
      return 2;
    }
    return 0;
  });
  if (code == kSkipExit) {
    GTEST_SKIP() << "cannot drop CAP_IPC_LOCK or set RLIMIT_MEMLOCK in a child here";
  }
  EXPECT_EQ(code, 0);
}

TEST(PeriodicLoop, NextDeadlinePolicies) {
  constexpr std::int64_t kPeriod = 10;
  auto on_time = next_deadline(100, 105, kPeriod, OverrunPolicy::kSkip);
  EXPECT_EQ(on_time.deadline_ns, 110);
  EXPECT_FALSE(on_time.overrun);
  auto just_late = next_deadline(100, 110, kPeriod, OverrunPolicy::kSkip);
  EXPECT_TRUE(just_late.overrun) << "finishing at the next deadline is an overrun";
  EXPECT_EQ(just_late.deadline_ns, 120);
  EXPECT_EQ(just_late.skipped_periods, 1U);
  auto very_late = next_deadline(100, 135, kPeriod, OverrunPolicy::kSkip);
  EXPECT_EQ(very_late.deadline_ns, 140);
  EXPECT_EQ(very_late.skipped_periods, 3U) << "110, 120 and 130 skipped";
  auto catch_up = next_deadline(100, 135, kPeriod, OverrunPolicy::kCatchUp);
  EXPECT_TRUE(catch_up.overrun);
  EXPECT_EQ(catch_up.deadline_ns, 110) << "stays on the grid, in the past";
  EXPECT_EQ(catch_up.skipped_periods, 0U);
}

struct Recorded {
  std::vector<Tick> ticks;
};

Recorded run_loop(PeriodicLoop& loop, int cycles, int stall_cycle, std::int64_t stall_ns) {
  Recorded r;
  r.ticks.reserve(static_cast<std::size_t>(cycles));
  std::stop_source never;
  loop.run(never.get_token(), [&](const Tick& tick) {
    r.ticks.push_back(tick);
    if (static_cast<int>(tick.cycle) == stall_cycle) {
      fbpf::drivers::platform::sleep_until_ns(fbpf::drivers::platform::now_ns() + stall_ns);
    }
    return static_cast<int>(tick.cycle) + 1 < cycles;
  });
  return r;
}

TEST(PeriodicLoop, WakesOnTheGridNeverEarlyAndRecordsEveryCycle) {
  PeriodicLoop loop({.period_ns = 1 * kNsPerMs});
  const auto r = run_loop(loop, 30, -1, 0);
  ASSERT_EQ(r.ticks.size(), 30U);
  EXPECT_EQ(loop.stats().cycles, 30U);
  EXPECT_EQ(loop.wake_latency().count(), 30U);
  EXPECT_EQ(loop.work_time().count(), 30U);
  for (std::size_t i = 0; i < r.ticks.size(); ++i) {
    EXPECT_EQ(r.ticks[i].cycle, i);
    EXPECT_GE(r.ticks[i].latency_ns(), 0) << "an absolute sleep never returns early";
    EXPECT_EQ((r.ticks[i].deadline_ns - r.ticks[0].deadline_ns) % kNsPerMs, 0) << "on the grid";
    if (i > 0) {
      EXPECT_GT(r.ticks[i].deadline_ns, r.ticks[i - 1].deadline_ns);
    }
  }
  // Whatever the machine's load, skipped periods account for every gap in the grid.
  const auto span = (r.ticks.back().deadline_ns - r.ticks.front().deadline_ns) / kNsPerMs;
  EXPECT_EQ(static_cast<std::uint64_t>(span), 29U + loop.stats().skipped_periods);
}

TEST(PeriodicLoop, SkipPolicyDropsTheMissedGridPoints) {
  constexpr std::int64_t kPeriod = 2 * kNsPerMs;
  PeriodicLoop loop({.period_ns = kPeriod, .on_overrun = OverrunPolicy::kSkip});
  const auto r = run_loop(loop, 4, 1, 5 * kNsPerMs);  // cycle 1 takes 2.5 periods
  ASSERT_EQ(r.ticks.size(), 4U);
  EXPECT_GE(loop.stats().overruns, 1U);
  EXPECT_GE(loop.stats().skipped_periods, 2U);
  EXPECT_GE(r.ticks[2].deadline_ns - r.ticks[1].deadline_ns, 3 * kPeriod)
      << "the two grid points inside the stall were skipped";
  EXPECT_EQ((r.ticks[2].deadline_ns - r.ticks[1].deadline_ns) % kPeriod, 0);
}

TEST(PeriodicLoop, CatchUpPolicyRunsTheMissedCyclesLate) {
  constexpr std::int64_t kPeriod = 2 * kNsPerMs;
  PeriodicLoop loop({.period_ns = kPeriod, .on_overrun = OverrunPolicy::kCatchUp});
  const auto r = run_loop(loop, 5, 1, 5 * kNsPerMs);
  ASSERT_EQ(r.ticks.size(), 5U);
  EXPECT_GE(loop.stats().overruns, 1U);
  EXPECT_EQ(loop.stats().skipped_periods, 0U);
  for (std::size_t i = 1; i < r.ticks.size(); ++i) {
    EXPECT_EQ(r.ticks[i].deadline_ns - r.ticks[i - 1].deadline_ns, kPeriod) << "no grid point lost";
  }
  EXPECT_GE(r.ticks[2].latency_ns(), 3 * kNsPerMs) << "cycle 2 was due 3 ms before the stall ended";
}

TEST(PeriodicLoop, StopsWhenAskedFromAnotherThread) {
  PeriodicLoop loop({.period_ns = 1 * kNsPerMs});
  auto thread = RtThread::start(
      {.name = "fbpf-loop", .fifo_priority = 0},
      [&](const std::stop_token& stop) { loop.run(stop, [](const Tick&) { return true; }); });
  ASSERT_TRUE(thread.has_value());
  while (loop.stats().cycles < 5) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  thread->request_stop();
  thread->join();
  EXPECT_GE(loop.stats().cycles, 5U);
  EXPECT_EQ(loop.wake_latency().count(), loop.stats().cycles);
}

}  // namespace
