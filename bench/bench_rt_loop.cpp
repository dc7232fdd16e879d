// Our periodic loop against cyclictest (rt-tests), same run, same priority, same interval, same
// CPU: the ratio of their p99 wake-up latencies at 100 Hz and 1 kHz (docs/realtime.md §3).
//
// The two run at the same time, on the same CPU, at the same priority: on a shared VM the wake-up
// latency is mostly the host's scheduling of the vCPU, which changes from second to second, and
// only simultaneous runs see the same host. (Run one after the other, the p99 ratio swung between
// 0.5 and 2.5 from run to run here.) cyclictest starts first; our loop starts kMarginMs later and
// stops kMarginMs before it, so every cycle of ours has cyclictest running beside it; both have
// random phases, so on the rare cycle where both wake together, either may wait a few µs for the
// other, alike. kRounds rounds per interval. Our loop runs in an RtThread (SCHED_FIFO at
// kPriority when permitted, else SCHED_OTHER, and cyclictest is then run at -p 0 too), pinned to
// kCpu; the process locks its memory when safe and cyclictest gets -m exactly then. cyclictest
// runs with --default-system (it does not hold /dev/cpu_dma_latency at 0), as our loop does not.
// The summary's loop_p99_us / cyclictest_p99_us / ratio are the 1 kHz figures (the harder case);
// the *_100hz keys are the same at 100 Hz. Without cyclictest the benchmark says so and fails.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>

#include <sys/wait.h>

#include "bench/summary.hpp"
#include "core/common/units.hpp"
#include "core/rt/latency_histogram.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/periodic_loop.hpp"
#include "drivers/platform/rt_thread.hpp"

namespace {

namespace rt = fbpf::core::rt;
namespace platform = fbpf::drivers::platform;

constexpr int kPriority = 80;
constexpr int kCpu = 1;
constexpr int kRounds = 8;
constexpr std::int64_t kMarginMs = 150;
constexpr std::int64_t kHistogramMaxUs = 100'000;  // cyclictest -h: buckets of 1 µs up to this

struct Setup {
  platform::MemoryLockReport memory;
  bool fifo = false;
  int cpu = 0;
};

Setup& setup() {
  static Setup s = [] {
    Setup result;
    result.memory = platform::lock_memory();
    const int cpus = static_cast<int>(std::thread::hardware_concurrency());
    result.cpu = cpus > kCpu ? kCpu : 0;
    // Probe: can a thread get SCHED_FIFO here?
    auto probe = platform::RtThread::start({.name = "fifo-probe", .fifo_priority = kPriority},
                                           [](const std::stop_token&) {});
    result.fifo = probe && probe->report().realtime();
    std::fprintf(stderr, "# %s\n# %s\n", result.memory.describe().c_str(),
                 probe ? probe->report().describe().c_str() : "probe thread failed to start");
    return result;
  }();
  return s;
}

// Our loop for `cycles` cycles of `interval_us`, merged into `into`.
void run_ours(std::int64_t interval_us, std::int64_t cycles, rt::LatencyHistogram& into) {
  const Setup& s = setup();
  platform::PeriodicLoop loop({.period_ns = interval_us * fbpf::core::kNsPerUs});
  auto thread = platform::RtThread::start(
      {.name = "bench-loop", .fifo_priority = s.fifo ? kPriority : 0, .cpu = s.cpu},
      [&](const std::stop_token& stop) {
        loop.run(stop, [&](const platform::Tick& tick) {
          return static_cast<std::int64_t>(tick.cycle) + 1 < cycles;
        });
      });
  if (thread) {
    thread->join();
  }
  into.merge_from(loop.wake_latency());
}

// cyclictest for `cycles` loops of `interval_us`, and our loop beside it for the same interval
// minus kMarginMs at each end; their histograms merged into `ours` and `theirs` (ns). False when
// cyclictest could not run.
bool run_side_by_side(std::int64_t interval_us, std::int64_t cycles, rt::LatencyHistogram& ours,
                      rt::LatencyHistogram& theirs) {
  const Setup& s = setup();
  rt::LatencyHistogram& into = theirs;
  const std::string command = "cyclictest -q --default-system -t 1 -a " + std::to_string(s.cpu) +
                              " -p " + std::to_string(s.fifo ? kPriority : 0) + " -i " +
                              std::to_string(interval_us) + " -l " + std::to_string(cycles) +
                              " -h " + std::to_string(kHistogramMaxUs) +
                              (s.memory.locked() ? " -m" : "") + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    return false;
  }
  const std::int64_t margin_cycles = kMarginMs * 1000 / interval_us;
  platform::sleep_until_ns(platform::now_ns() + kMarginMs * fbpf::core::kNsPerMs);
  run_ours(interval_us, std::max<std::int64_t>(cycles - 2 * margin_cycles, 1), ours);
  char line[256];
  std::uint64_t total = 0;
  std::int64_t max_us = -1;
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    long long bucket_us = 0;
    unsigned long long count = 0;
    if (line[0] != '#' && std::sscanf(line, "%lld %llu", &bucket_us, &count) == 2) {
      for (unsigned long long i = 0; i < count; ++i) {
        into.record(bucket_us * fbpf::core::kNsPerUs);
      }
      total += count;
    } else if (std::sscanf(line, "# Histogram Overflows: %llu", &count) == 1) {
      for (unsigned long long i = 0; i < count; ++i) {
        into.record(kHistogramMaxUs * fbpf::core::kNsPerUs);  // at least this much
      }
      total += count;
    } else if (std::sscanf(line, "# Max Latencies: %lld", &bucket_us) == 1) {
      max_us = bucket_us;
    }
  }
  const int status = pclose(pipe);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 && total > 0 && max_us >= 0;
}

void BM_loop_vs_cyclictest(benchmark::State& state) {
  const std::int64_t interval_us = state.range(0);
  const std::int64_t cycles = state.range(1);
  rt::LatencyHistogram ours;
  rt::LatencyHistogram theirs;
  bool cyclictest_ok = true;
  for (auto _ : state) {
    for (int round = 0; round < kRounds && cyclictest_ok; ++round) {
      cyclictest_ok = run_side_by_side(interval_us, cycles, ours, theirs);
    }
  }
  if (!cyclictest_ok) {
    state.SkipWithError("cyclictest did not run (install rt-tests: scripts/setup.sh)");
    return;
  }
  const auto a = ours.summary();
  const auto b = theirs.summary();
  // cyclictest reports whole µs (truncated): compare at that resolution.
  const auto us = [](std::int64_t ns) {
    const std::int64_t whole_us = ns / fbpf::core::kNsPerUs;
    return static_cast<double>(whole_us);
  };
  state.counters["loop_p50_us"] = us(a.p50_ns);
  state.counters["loop_p99_us"] = us(a.p99_ns);
  state.counters["loop_max_us"] = us(a.max_ns);
  state.counters["cyclictest_p50_us"] = us(b.p50_ns);
  state.counters["cyclictest_p99_us"] = us(b.p99_ns);
  state.counters["cyclictest_max_us"] = us(b.max_ns);
  state.counters["samples"] = static_cast<double>(a.count);
  state.counters["fifo"] = setup().fifo ? 1 : 0;
}
// {interval µs, cycles per cyclictest run}: 100 Hz for 6 s, 1 kHz for 1.5 s, each kRounds times
// (ours 0.3 s shorter each time).
BENCHMARK(BM_loop_vs_cyclictest)
    ->Args({10'000, 600})
    ->Args({1'000, 1'500})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

std::string summarize(const fbpf::bench::Figures& f) {
  using fbpf::bench::counter;
  const std::string khz = "BM_loop_vs_cyclictest/1000/1500/iterations:1";
  const std::string hz = "BM_loop_vs_cyclictest/10000/600/iterations:1";
  const double loop_1k = counter(f, khz, "loop_p99_us");
  const double cyc_1k = counter(f, khz, "cyclictest_p99_us");
  const double loop_100 = counter(f, hz, "loop_p99_us");
  const double cyc_100 = counter(f, hz, "cyclictest_p99_us");
  // A p99 of 0 µs (sub-µs wake-ups) would make the ratio meaningless: floor both at 1 µs.
  const auto ratio = [](double a, double b) { return std::max(a, 1.0) / std::max(b, 1.0); };
  char line[512];
  std::snprintf(line, sizeof line,
                "loop_p99_us=%.0f cyclictest_p99_us=%.0f ratio=%.2f loop_p99_us_100hz=%.0f "
                "cyclictest_p99_us_100hz=%.0f ratio_100hz=%.2f loop_max_us=%.0f "
                "cyclictest_max_us=%.0f fifo=%d",
                loop_1k, cyc_1k, ratio(loop_1k, cyc_1k), loop_100, cyc_100,
                ratio(loop_100, cyc_100), counter(f, khz, "loop_max_us"),
                counter(f, khz, "cyclictest_max_us"), setup().fifo ? 1 : 0);
  return line;
}

}  // namespace

int main(int argc, char** argv) {
  return fbpf::bench::run_with_summary(argc, argv, summarize);
}
