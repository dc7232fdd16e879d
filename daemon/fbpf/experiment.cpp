#include "daemon/fbpf/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <numeric>
#include <random>
#include <thread>

#include "core/common/units.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/quadrotor.hpp"
#include "daemon/common/config.hpp"
#include "drivers/platform/read_file.hpp"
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

const std::vector<Mode>& experiment_modes() {
  static const std::vector<Mode> modes = {
      {"straight", "λ = 1: the goal direction alone (the paper's baseline)",
       [](TrialSetup& s) { s.field.lambda = 1.0; }},
      {"fbpf", "the paper's flight settings: λ = 0.45, θ̂_cs = 30°, p_c = p_o; homography inliers",
       [](TrialSetup&) {}},
      {"fbpf-fmodel", "fbpf with the paper's fundamental-matrix (8-point RANSAC) inlier test",
       [](TrialSetup& s) { s.tracker.model = vision::InlierModel::kFundamental; }},
      {"fbpf-repulsive", "fbpf with repulsive outliers (q = −0.25)",
       [](TrialSetup& s) { s.field.repulsive_weight = kRepulsiveWeight; }},
      {"fbpf-adaptive", "fbpf with λ adapted while flying (core/control's rule)",
       [](TrialSetup& s) { s.control.shaping.lambda_adapt.enabled = true; }},
      {"fbpf-grid", "fbpf with the tracker's grid selection (best corner per cell)",
       [](TrialSetup& s) { s.tracker.selection = vision::FeatureSelection::kGrid; }},
  };
  return modes;
}

const Mode* find_mode(const std::string& name) {
  for (const Mode& m : experiment_modes()) {
    if (m.name == name) {
      return &m;
    }
  }
  return nullptr;
}

core::sim::TrialInput trial_input(std::uint64_t experiment_seed, int trial) {
  std::seed_seq seq{static_cast<std::uint32_t>(experiment_seed),
                    static_cast<std::uint32_t>(experiment_seed >> 32),
                    static_cast<std::uint32_t>(trial)};
  std::mt19937_64 rng(seq);
  std::normal_distribution<double> normal(0.0, 1.0);
  core::sim::TrialInput input;
  input.seed = rng();
  input.start_offset_m = {kStartSigmaM * normal(rng), kStartSigmaM * normal(rng)};
  input.yaw_offset_rad = kStartYawSigmaDeg * M_PI / 180.0 * normal(rng);
  return input;
}

Expected<std::vector<ProbeSample>> probe_straight_line(const TrialSetup& setup, double speed_mps) {
  auto camera = vision::CameraModel::create(setup.camera);
  if (!camera) {
    return Unexpected(camera.error());
  }
  auto renderer =
      setup.render_geometry
          ? core::sim::CameraRenderer::create(setup.render_geometry, setup.photometric, 1)
          : core::sim::CameraRenderer::create(*camera, setup.photometric, 1);
  if (!renderer) {
    return Unexpected(renderer.error());
  }
  auto tracker = vision::Tracker::create(setup.tracker, *camera);
  if (!tracker) {
    return Unexpected(tracker.error());
  }
  const core::sim::Arena& arena = *setup.arena;
  const core::sim::Vec2 line = arena.goal_m - arena.start_m;
  const double length = line.norm();
  const double yaw = std::atan2(line.y(), line.x());
  const Eigen::Matrix3d r_world_body = core::sim::rotation_from_euler(0.0, 0.0, yaw);
  const double step_m = speed_mps / setup.camera_rate_hz;
  std::vector<ProbeSample> out;
  cv::Mat frame;
  std::int64_t t_ns = 0;
  for (double along = 0.0; along <= length; along += step_m) {
    const core::sim::Vec2 xy = arena.start_m + line * (along / length);
    const auto pose = core::sim::camera_pose({xy.x(), xy.y(), arena.flight_height_m}, r_world_body,
                                             core::pf::downward_camera_rotation());
    renderer->render(*setup.floor, pose, pose, frame);
    const vision::TrackResult& r = tracker->process(frame, t_ns);
    t_ns += static_cast<std::int64_t>(1e9 / setup.camera_rate_hz);
    if (r.frame_index > 0) {
      out.push_back({along, r.inlier_count});
    }
  }
  return out;
}

Expected<vision::CameraParams> load_calibration(const std::filesystem::path& path) {
  auto text = drivers::platform::read_file(path, config::kMaxTextFileBytes);
  if (!text) {
    return Unexpected(text.error());
  }
  return vision::parse_opencv_calibration(*text, path.string());
}

Expected<TrialSetup> paper_setup(const ArenaFile& arena, const core::sim::FloorMap& floor,
                                 const vision::CameraParams& camera, double timeout_s) {
  TrialSetup s;
  s.arena = &arena.arena;
  s.floor = &floor;
  s.camera = camera;
  s.photometric = arena.photometric;
  // The renderer's tables for this camera, built once: every trial's renderer shares them.
  auto model = vision::CameraModel::create(camera);
  if (!model) {
    return Unexpected(model.error());
  }
  auto geometry = core::sim::RenderGeometry::create(*model, s.photometric);
  if (!geometry) {
    return Unexpected(geometry.error());
  }
  s.render_geometry = std::move(*geometry);
  s.timeout_s = timeout_s;
  // The fence around the arena (the controller's default is sized for the paper's 4 m × 3 m).
  s.control.geofence.x_min_m = -0.3;
  s.control.geofence.y_min_m = -0.3;
  s.control.geofence.x_max_m = arena.arena.size_m.x() + 0.3;
  s.control.geofence.y_max_m = arena.arena.size_m.y() + 0.3;
  if (auto ok = core::pf::validate(s.field); !ok) {
    return Unexpected(ok.error());
  }
  return s;
}

Expected<ExperimentResult> run_experiment(
    const ExperimentOptions& options, std::unique_ptr<core::sim::FloorMap>& floor,
    const std::function<void(int done, int total)>& progress) {
  if (options.trials < 1 || options.trials > 10000) {
    return make_error("--trials must be in [1, 10000]");
  }
  ExperimentResult out;
  auto arena = load_arena(options.arena);
  if (!arena) {
    return Unexpected(arena.error());
  }
  out.arena = std::make_unique<ArenaFile>(std::move(*arena));
  auto camera = load_calibration(options.calibration);
  if (!camera) {
    return Unexpected(camera.error());
  }
  auto built = core::sim::FloorMap::build(out.arena->arena);
  if (!built) {
    return make_error(options.arena.string() + ": " + built.error().message);
  }
  floor = std::make_unique<core::sim::FloorMap>(std::move(*built));
  auto base = paper_setup(*out.arena, *floor, *camera, options.timeout_s);
  if (!base) {
    return Unexpected(base.error());
  }
  out.base = *base;
  out.modes = options.modes;
  if (out.modes.empty()) {
    for (const Mode& m : experiment_modes()) {
      out.modes.push_back(m.name);
    }
  }
  std::vector<TrialSetup> setups;
  for (const std::string& name : out.modes) {
    const Mode* mode = find_mode(name);
    if (!mode) {
      std::string list;
      for (const Mode& m : experiment_modes()) {
        list += (list.empty() ? "" : ", ") + m.name;
      }
      return make_error("unknown mode \"" + name + "\" (modes: " + list + ")");
    }
    TrialSetup s = *base;
    mode->apply(s);
    setups.push_back(s);
  }
  for (std::size_t m = 0; m < out.modes.size(); ++m) {
    for (int i = 0; i < options.trials; ++i) {
      TrialRecord r;
      r.mode = out.modes[m];
      r.trial = i;
      r.input = trial_input(options.seed, i);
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
