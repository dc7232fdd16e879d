// core/rt primitives side by side in one run: our SpscRing vs boost::lockfree::spsc_queue vs
// moodycamel::ReaderWriterQueue (throughput and round trip between two pinned threads, the
// rigtorp/SPSCQueue benchmark's method); the latest-value cell's write and read, alone and
// contended; latency-histogram record; trace record; event-log push.
//
// Repetitions are interleaved at random (unless the command line says otherwise), so a burst of
// load from other users of a shared machine hits every queue alike; the summary uses medians.
// Queue figures are wall time (two threads); the other figures are the benchmark thread's CPU
// time per operation (the wall time of a one-thread loop on a shared machine mostly measures
// preemption by other processes). Contended figures: the other thread spins on the other core.
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <boost/lockfree/spsc_queue.hpp>
#include <pthread.h>
#include <readerwriterqueue/readerwriterqueue.h>
#include <sched.h>

#include "bench/summary.hpp"
#include "core/rt/event_log.hpp"
#include "core/rt/latency_histogram.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/seqlock.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/rt/trace_buffer.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/rt_thread.hpp"
#include "drivers/platform/trace_scope.hpp"

namespace {

namespace rt = fbpf::core::rt;
namespace platform = fbpf::drivers::platform;

constexpr std::size_t kQueueCapacity = 4096;
// Many short repetitions rather than a few long ones: on this kind of shared VM the cost of moving
// a cache line between the two vCPUs changes several-fold from second to second (where the host
// runs them), so each queue must sample the same mix of moments; the summary takes medians.
constexpr std::int64_t kThroughputItems = 250'000;
constexpr std::int64_t kRoundTrips = 10'000;
constexpr int kQueueRepeats = 21;
constexpr int kMainCpu = 0;
constexpr int kHelperCpu = 1;

// Two-thread benchmarks spin. On a shared machine a spinning thread is preempted by other users'
// processes for whole time slices, and then the figure measures the scheduler, not the queue;
// so when permitted (and FBPF_BENCH_FIFO is not 0) the pinned threads run SCHED_FIFO at priority
// 1 for the short bursts they run (about 2 s in all; RT throttling keeps 5 % for everyone else).
constexpr int kSpinPriority = 1;

bool spin_fifo() {
  static const bool allowed = [] {
    const char* env = std::getenv("FBPF_BENCH_FIFO");
    // On one CPU two SCHED_FIFO threads spinning for each other would never let the other run.
    if ((env != nullptr && std::string(env) == "0") || std::thread::hardware_concurrency() < 2) {
      return false;
    }
    sched_param probe{};
    probe.sched_priority = kSpinPriority;
    int policy = 0;
    sched_param saved{};
    pthread_getschedparam(pthread_self(), &policy, &saved);
    const bool ok = pthread_setschedparam(pthread_self(), SCHED_FIFO, &probe) == 0;
    pthread_setschedparam(pthread_self(), policy, &saved);
    return ok;
  }();
  return allowed;
}

// Pins the calling thread to `cpu` when the machine has it (no-op on a one-CPU machine) and
// makes it SCHED_FIFO when spin_fifo().
void pin_to(int cpu) {
  if (cpu < static_cast<int>(std::thread::hardware_concurrency())) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(cpu), &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  }
  if (spin_fifo()) {
    sched_param param{};
    param.sched_priority = kSpinPriority;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  }
}

// The other thread of a two-thread benchmark, pinned to kHelperCpu (SCHED_FIFO when
// spin_fifo()). RtThread::start returns once the thread has moved there, so the calling thread
// may spin at once even when it is SCHED_FIFO on the CPU the new thread started on.
platform::RtThread start_helper(platform::RtThread::Body body) {
  const bool two_cpus = std::thread::hardware_concurrency() > kHelperCpu;
  auto thread = platform::RtThread::start({.name = "bench-helper",
                                           .fifo_priority = spin_fifo() ? kSpinPriority : 0,
                                           .cpu = two_cpus ? kHelperCpu : -1},
                                          std::move(body));
  if (!thread) {
    std::fprintf(stderr, "bench_rt: %s\n", thread.error().message.c_str());
    std::abort();
  }
  return std::move(thread).value();
}

// Restores the benchmark thread's affinity and scheduling when a benchmark ends.
class PinnedScope {
 public:
  explicit PinnedScope(int cpu) {
    pthread_getaffinity_np(pthread_self(), sizeof saved_cpus_, &saved_cpus_);
    pthread_getschedparam(pthread_self(), &saved_policy_, &saved_param_);
    pin_to(cpu);
  }
  PinnedScope(const PinnedScope&) = delete;
  PinnedScope& operator=(const PinnedScope&) = delete;
  ~PinnedScope() {
    pthread_setschedparam(pthread_self(), saved_policy_, &saved_param_);
    pthread_setaffinity_np(pthread_self(), sizeof saved_cpus_, &saved_cpus_);
  }

 private:
  cpu_set_t saved_cpus_{};
  int saved_policy_ = SCHED_OTHER;
  sched_param saved_param_{};
};

// The three queues behind one interface: push / pop that fail instead of waiting.
struct OurRing {
  rt::SpscRing<std::int64_t> q{kQueueCapacity};
  bool push(std::int64_t v) { return q.try_push(v); }
  bool pop(std::int64_t& v) { return q.try_pop(v); }
};
struct BoostQueue {
  boost::lockfree::spsc_queue<std::int64_t> q{kQueueCapacity};
  bool push(std::int64_t v) { return q.push(v); }
  bool pop(std::int64_t& v) { return q.pop(v); }
};
struct MoodycamelQueue {
  // try_enqueue only: enqueue() would allocate a new block when full (docs/realtime.md §1).
  moodycamel::ReaderWriterQueue<std::int64_t> q{kQueueCapacity};
  bool push(std::int64_t v) { return q.try_enqueue(v); }
  bool pop(std::int64_t& v) { return q.try_dequeue(v); }
};

// Busy-wait until the queue takes (or yields) one item: the benchmarks time the queues, not a wait.
template <class Queue>
void spin_push(Queue& queue, std::int64_t value) {
  while (!queue.push(value)) {
    rt::cpu_relax();
  }
}

template <class Queue>
void spin_pop(Queue& queue, std::int64_t& value) {
  while (!queue.pop(value)) {
    rt::cpu_relax();
  }
}

template <class Queue>
void BM_throughput(benchmark::State& state) {
  PinnedScope pinned(kMainCpu);
  std::int64_t sum_errors = 0;
  for (auto _ : state) {
    Queue queue;
    // The producer starts when the clock does: left to start at once it would fill the queue
    // untimed, and the figure would depend on how fast each queue fills up while the consumer
    // is still being set up.
    std::atomic<bool> go{false};
    platform::RtThread producer = start_helper([&](const std::stop_token&) {
      // Acquire/release: only the handshake; the queue orders its own elements.
      while (!go.load(std::memory_order_acquire)) {
        rt::cpu_relax();
      }
      for (std::int64_t i = 0; i < kThroughputItems; ++i) {
        spin_push(queue, i);
      }
    });
    const std::int64_t start_ns = platform::now_ns();
    go.store(true, std::memory_order_release);
    std::int64_t value = 0;
    for (std::int64_t i = 0; i < kThroughputItems; ++i) {
      spin_pop(queue, value);
      sum_errors += value == i ? 0 : 1;
    }
    const std::int64_t elapsed_ns = platform::now_ns() - start_ns;
    producer.join();
    state.SetIterationTime(static_cast<double>(elapsed_ns) * 1e-9);
    state.counters["mops"] =
        static_cast<double>(kThroughputItems) / (static_cast<double>(elapsed_ns) * 1e-3);
  }
  if (sum_errors != 0) {
    state.SkipWithError("items arrived out of order");
  }
}

template <class Queue>
void BM_round_trip(benchmark::State& state) {
  PinnedScope pinned(kMainCpu);
  for (auto _ : state) {
    Queue ping;
    Queue pong;
    platform::RtThread echo = start_helper([&](const std::stop_token&) {
      std::int64_t v = 0;
      for (std::int64_t i = 0; i < kRoundTrips; ++i) {
        spin_pop(ping, v);
        spin_push(pong, v);
      }
    });
    const std::int64_t start_ns = platform::now_ns();
    std::int64_t v = 0;
    for (std::int64_t i = 0; i < kRoundTrips; ++i) {
      spin_push(ping, i);
      spin_pop(pong, v);
    }
    const std::int64_t elapsed_ns = platform::now_ns() - start_ns;
    echo.join();
    state.SetIterationTime(static_cast<double>(elapsed_ns) * 1e-9);
    state.counters["rtt_ns"] = static_cast<double>(elapsed_ns) / static_cast<double>(kRoundTrips);
  }
}

constexpr int kRepeats = 5;
#define FBPF_QUEUE_BENCH(func, queue) \
  BENCHMARK_TEMPLATE(func, queue)     \
      ->Name(#func "/" #queue)        \
      ->UseManualTime()               \
      ->Iterations(1)                 \
      ->Repetitions(kQueueRepeats)    \
      ->ReportAggregatesOnly(true)
FBPF_QUEUE_BENCH(BM_throughput, OurRing);
FBPF_QUEUE_BENCH(BM_throughput, BoostQueue);
FBPF_QUEUE_BENCH(BM_throughput, MoodycamelQueue);
FBPF_QUEUE_BENCH(BM_round_trip, OurRing);
FBPF_QUEUE_BENCH(BM_round_trip, BoostQueue);
FBPF_QUEUE_BENCH(BM_round_trip, MoodycamelQueue);

// A pose-sized payload: 64 bytes, 8 words.
struct Pose {
  double p_w_m[3];
  double q_w_b[4];
  std::int64_t stamp_ns;
};

void BM_cell_write(benchmark::State& state) {
  rt::LatestCell<Pose> cell;
  Pose pose{};
  for (auto _ : state) {
    pose.stamp_ns += 1;
    cell.publish(pose);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_cell_write)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

void BM_cell_read(benchmark::State& state) {
  rt::LatestCell<Pose> cell;
  cell.publish(Pose{});
  rt::LatestReader<Pose> reader(cell);
  Pose out{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(reader.read(out));
  }
}
BENCHMARK(BM_cell_read)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

// The other side runs flat out on the other core: the cache line bounces on every access.
void BM_cell_read_contended(benchmark::State& state) {
  PinnedScope pinned(kMainCpu);
  rt::LatestCell<Pose> cell;
  platform::RtThread writer = start_helper([&](const std::stop_token& stop) {
    Pose pose{};
    while (!stop.stop_requested()) {
      pose.stamp_ns += 1;
      cell.publish(pose);
    }
  });
  rt::LatestReader<Pose> reader(cell);
  Pose out{};
  std::uint64_t busy = 0;
  for (auto _ : state) {
    busy += reader.read(out).status == rt::ReadStatus::kBusy ? 1U : 0U;
  }
  writer.request_stop();
  writer.join();
  state.counters["busy"] = static_cast<double>(busy);
}
BENCHMARK(BM_cell_read_contended)->MinTime(0.1)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

void BM_cell_write_contended(benchmark::State& state) {
  PinnedScope pinned(kMainCpu);
  rt::LatestCell<Pose> cell;
  platform::RtThread reader_thread = start_helper([&](const std::stop_token& stop) {
    rt::LatestReader<Pose> reader(cell);
    Pose out{};
    while (!stop.stop_requested()) {
      benchmark::DoNotOptimize(reader.read(out));
    }
  });
  Pose pose{};
  for (auto _ : state) {
    pose.stamp_ns += 1;
    cell.publish(pose);
  }
  reader_thread.request_stop();
  reader_thread.join();
}
BENCHMARK(BM_cell_write_contended)->MinTime(0.1)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

std::vector<std::int64_t> latencies() {
  std::mt19937_64 rng(5);
  std::lognormal_distribution<double> d(std::log(50'000.0), 1.0);
  std::vector<std::int64_t> v(4096);
  for (auto& x : v) {
    x = static_cast<std::int64_t>(d(rng));
  }
  return v;
}

void BM_histogram_record(benchmark::State& state) {
  rt::LatencyHistogram histogram;
  const auto values = latencies();
  std::size_t i = 0;
  for (auto _ : state) {
    histogram.record(values[i++ & (values.size() - 1)]);
  }
  benchmark::DoNotOptimize(histogram.count());
}
BENCHMARK(BM_histogram_record)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

void BM_trace_record(benchmark::State& state) {
  rt::TraceBuffer trace(1 << 16);
  std::int64_t t = 0;
  for (auto _ : state) {
    trace.slice("stage", t, t + 100, t);
    t += 1000;
  }
  benchmark::DoNotOptimize(trace.recorded());
}
BENCHMARK(BM_trace_record)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

// A TraceScope reads the clock twice: the cost of instrumenting a stage, all in.
void BM_trace_scope(benchmark::State& state) {
  rt::TraceBuffer trace(1 << 16);
  for (auto _ : state) {
    platform::TraceScope scope(&trace, "stage");
  }
  benchmark::DoNotOptimize(trace.recorded());
}
BENCHMARK(BM_trace_scope)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

void BM_event_log_push(benchmark::State& state) {
  rt::EventLog log(1024);
  rt::EventRecord record;
  std::int64_t t = 0;
  for (auto _ : state) {
    log.log(1, t++, std::uint64_t{7}, 2.5);
    log.try_pop(record);  // keep the ring from filling: the push is what is measured
  }
  benchmark::DoNotOptimize(record);
}
BENCHMARK(BM_event_log_push)->Repetitions(kRepeats)->ReportAggregatesOnly(true);

std::string summarize(const fbpf::bench::Figures& f) {
  using fbpf::bench::counter;
  const auto queue = [&](const char* bench, const char* name, const char* key) {
    return counter(f, std::string(bench) + "/" + name + "/iterations:1/manual_time", key);
  };
  // Thread CPU time per operation: on a shared machine the wall time of a one-thread loop
  // mostly measures how often other users' processes preempted it.
  const auto cpu_ns = [&f](const char* name) { return fbpf::bench::cpu_ns(f, name); };
  const double spsc = queue("BM_throughput", "OurRing", "mops");
  const double boost = queue("BM_throughput", "BoostQueue", "mops");
  const double moody = queue("BM_throughput", "MoodycamelQueue", "mops");
  const double spsc_rtt = queue("BM_round_trip", "OurRing", "rtt_ns");
  const double boost_rtt = queue("BM_round_trip", "BoostQueue", "rtt_ns");
  const double moody_rtt = queue("BM_round_trip", "MoodycamelQueue", "rtt_ns");
  char line[768];
  std::snprintf(line, sizeof line,
                "spsc_mops=%.1f boost_mops=%.1f moodycamel_mops=%.1f spsc_rtt_ns=%.0f "
                "boost_rtt_ns=%.0f moodycamel_rtt_ns=%.0f spsc_vs_boost=%.2f "
                "spsc_vs_moodycamel=%.2f cell_write_ns=%.1f cell_read_ns=%.1f "
                "cell_write_contended_ns=%.1f cell_read_contended_ns=%.1f "
                "histogram_record_ns=%.1f trace_record_ns=%.1f trace_scope_ns=%.1f "
                "event_log_push_pop_ns=%.1f spin_fifo=%d",
                spsc, boost, moody, spsc_rtt, boost_rtt, moody_rtt, spsc / boost, spsc / moody,
                cpu_ns("BM_cell_write"), cpu_ns("BM_cell_read"),
                cpu_ns("BM_cell_write_contended/min_time:0.100"),
                cpu_ns("BM_cell_read_contended/min_time:0.100"), cpu_ns("BM_histogram_record"),
                cpu_ns("BM_trace_record"), cpu_ns("BM_trace_scope"), cpu_ns("BM_event_log_push"),
                spin_fifo() ? 1 : 0);
  return line;
}

}  // namespace

int main(int argc, char** argv) {
  return fbpf::bench::run_interleaved_with_summary(argc, argv, summarize);
}
