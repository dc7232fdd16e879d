#include "daemon/fbpf/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <numeric>
#include <thread>

#include "core/common/units.hpp"
#include "daemon/world/modes.hpp"
#include "daemon/world/paper_setup.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::tool {

namespace {

using core::sim::TrialSetup;

// The trial's costs are measured in its thread's CPU time: on a shared machine wall time
// mostly measures the other processes.
std::int64_t thread_cpu_ns(void*) {
  return drivers::platform::thread_cpu_ns();
}

}  // namespace

Expected<ExperimentResult> run_experiment(
    const ExperimentOptions& options, std::unique_ptr<core::sim::FloorMap>& floor,
    const std::function<void(int done, int total)>& progress) {
  if (options.trials < 1 || options.trials > 10000) {
    return make_error("--trials must be in [1, 10000]");
  }
  ExperimentResult out;
  auto loaded = world::load_world(options.arena, options.calibration, options.timeout_s);
  if (!loaded) {
    return Unexpected(loaded.error());
  }
  // The setup points into the arena and the floor, which move here without moving in memory.
  out.arena = std::move(loaded->arena);
  floor = std::move(loaded->floor);
  out.base = loaded->setup;
  out.modes = options.modes;
  if (out.modes.empty()) {
    for (const world::Mode& m : world::experiment_modes()) {
      out.modes.push_back(m.name);
    }
  }
  std::vector<TrialSetup> setups;
  for (const std::string& name : out.modes) {
    const world::Mode* mode = world::find_mode(name);
    if (!mode) {
      return make_error("unknown mode \"" + name + "\" (modes: " + world::mode_names() + ")");
    }
    TrialSetup s = out.base;
    mode->apply(s);
    setups.push_back(s);
  }
  for (std::size_t m = 0; m < out.modes.size(); ++m) {
    for (int i = 0; i < options.trials; ++i) {
      TrialRecord r;
      r.mode = out.modes[m];
      r.trial = i;
      r.input = world::trial_input(options.seed, i);
      r.seed = r.input.seed;
      out.trials.push_back(std::move(r));
    }
  }

  const int total = static_cast<int>(out.trials.size());
  const int threads = std::clamp(options.threads, 1, 16);
  out.threads = threads;
  // Workers take trials longest first, so that the last one to finish is short and the other
  // workers idle little at the end: straight flights (the direct line) are the shortest, so
  // they go last. Each trial is independent of the order (its own seed and state).
  std::vector<int> order(static_cast<std::size_t>(total));
  std::iota(order.begin(), order.end(), 0);
  std::stable_partition(order.begin(), order.end(), [&](int i) {
    return out.trials[static_cast<std::size_t>(i)].mode != "straight";
  });
  std::atomic<int> next{0};
  int done = 0;  // guarded by done_mutex
  std::mutex done_mutex;
  std::condition_variable done_changed;
  std::vector<std::string> errors(out.trials.size());
  const std::int64_t start_ns = drivers::platform::now_ns();
  auto worker = [&] {
    for (int k = next.fetch_add(1, std::memory_order_relaxed); k < total;
         k = next.fetch_add(1, std::memory_order_relaxed)) {
      const int i = order[static_cast<std::size_t>(k)];
      TrialRecord& r = out.trials[static_cast<std::size_t>(i)];
      const std::size_t mode_index = static_cast<std::size_t>(i / options.trials);
      auto result = core::sim::run_trial(setups[mode_index], r.input, {.now_ns = &thread_cpu_ns});
      if (result) {
        r.result = std::move(*result);
      } else {
        errors[static_cast<std::size_t>(i)] = result.error().message;
      }
      {
        const std::lock_guard lock(done_mutex);
        ++done;
      }
      done_changed.notify_one();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back(worker);
  }
  {
    // Progress at most every 200 ms, and at once when the last trial ends.
    std::unique_lock lock(done_mutex);
    for (int shown = -1; shown < total;) {
      done_changed.wait_for(lock, std::chrono::milliseconds(200), [&] { return done == total; });
      const int d = done;
      if (progress && d != shown) {
        lock.unlock();
        progress(d, total);
        lock.lock();
      }
      shown = d;
    }
  }
  for (std::thread& t : pool) {
    t.join();
  }
  out.wall_s = core::ns_to_seconds(drivers::platform::now_ns() - start_ns);
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (!errors[i].empty()) {
      return make_error("trial " + std::to_string(out.trials[i].trial) + " of " +
                        out.trials[i].mode + ": " + errors[i]);
    }
  }
  return out;
}

}  // namespace fbpf::tool
