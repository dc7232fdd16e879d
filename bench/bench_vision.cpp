// The vision front end per frame, side by side on one rendered 720x480 floor sequence (300
// measured frames after 10 of warm-up), in the paper's policy (detection on every frame):
// (a) the pipeline a user writes first: goodFeaturesToTrack on the full frame every frame,
//     calcOpticalFlowPyrLK on images, findFundamentalMat(FM_RANSAC), default allocator;
// (b) fbpf's Tracker (default configuration: homography inlier test, forward-backward check).
// Reports p50/p99 per frame, allocations per frame (a counting malloc wraps glibc's; fbpf does
// not tune the allocator, so both run in this process with glibc's defaults), and inlier
// quality against the exact ground truth: inliers per frame, median error of inliers, and the
// share of inliers more than 1 px off. Then the corner strength map and Lucas-Kanade with their
// AVX2 and portable versions side by side (repetitions interleaved).
#include <algorithm>
#include <cstdio>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "bench/summary.hpp"
#include "core/vision/corners.hpp"
#include "core/vision/lucas_kanade.hpp"
#include "core/vision/pyramid.hpp"
#include "core/vision/tracker.hpp"
#include "drivers/platform/clock.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/unit/vision/render.hpp"

namespace {

using fbpf::core::vision::CameraModel;
using fbpf::core::vision::Tracker;
using fbpf::core::vision::TrackerConfig;

constexpr int kWarmupFrames = 10;
constexpr int kMeasuredFrames = 300;
constexpr int kTexturePx = 2048;
constexpr double kNoiseSigma = 2.0;
constexpr double kFalseInlierPx = 1.0;
const cv::Size kImage(720, 480);

struct Sequence {
  std::vector<cv::Mat> frames;
  std::vector<cv::Matx33d> h;
};

const Sequence& sequence() {
  static const Sequence s = [] {
    Sequence out;
    const cv::Mat texture = fbpf::test::make_texture(kTexturePx, 42);
    fbpf::test::Motion motion;
    motion.shift_u_px = 2.0;
    motion.shift_v_px = -1.0;
    motion.rotation_rad = 0.002;
    motion.scale_per_frame = 1.0005;
    motion.tilt = 0.0;
    out.frames = fbpf::test::render_sequence(texture, motion, kWarmupFrames + kMeasuredFrames,
                                             kImage, kNoiseSigma, &out.h);
    return out;
  }();
  return s;
}

using fbpf::drivers::platform::now_ns;
using fbpf::drivers::platform::thread_cpu_ns;

std::int64_t stage_clock(void*) {
  return now_ns();
}

struct Quality {
  std::vector<double> frame_ms;
  std::vector<double> cpu_ms;
  std::vector<double> errors_px;
  double inliers = 0.0;
  std::uint64_t allocations = 0;
  int frames = 0;

  // Runs one frame: wall time (the iteration's time), thread CPU time, allocations.
  template <class Frame>
  void measure(benchmark::State& state, Frame&& run) {
    const std::uint64_t a0 = fbpf::test::malloc_count();
    const std::int64_t c0 = thread_cpu_ns();
    const std::int64_t t0 = now_ns();
    run();
    const std::int64_t t1 = now_ns();
    const std::int64_t c1 = thread_cpu_ns();
    // Read before this function's own bookkeeping (which may grow its vectors).
    allocations += fbpf::test::malloc_count() - a0;
    cpu_ms.push_back(static_cast<double>(c1 - c0) * 1e-6);
    state.SetIterationTime(static_cast<double>(t1 - t0) * 1e-9);
    frame_ms.push_back(static_cast<double>(t1 - t0) * 1e-6);
    ++frames;
  }

  void add_pair(int k, cv::Point2f prev, cv::Point2f cur) {
    const auto& s = sequence();
    const cv::Point2d truth = fbpf::test::transfer(s.h[static_cast<std::size_t>(k - 1)],
                                                   s.h[static_cast<std::size_t>(k)], prev);
    errors_px.push_back(cv::norm(truth - cv::Point2d(cur)));
  }

  void report(benchmark::State& state) {
    std::sort(frame_ms.begin(), frame_ms.end());
    std::sort(cpu_ms.begin(), cpu_ms.end());
    auto quantile = [](const std::vector<double>& v, double q) {
      return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
    };
    auto at = [&](double q) { return quantile(frame_ms, q); };
    state.counters["cpu_p50_ms"] = quantile(cpu_ms, 0.50);
    state.counters["cpu_p99_ms"] = quantile(cpu_ms, 0.99);
    std::vector<double> e = errors_px;
    std::sort(e.begin(), e.end());
    const double bad = static_cast<double>(
        std::count_if(e.begin(), e.end(), [](double x) { return x > kFalseInlierPx; }));
    state.counters["p50_ms"] = at(0.50);
    state.counters["p99_ms"] = at(0.99);
    state.counters["allocs_per_frame"] = static_cast<double>(allocations) / frames;
    state.counters["inliers_per_frame"] = inliers / frames;
    state.counters["inlier_median_err_px"] = e.empty() ? -1.0 : e[e.size() / 2];
    state.counters["inliers_over_1px_pct"] =
        e.empty() ? -1.0 : 100.0 * bad / static_cast<double>(e.size());
  }
};

void BM_fbpf_tracker(benchmark::State& state) {
  const Sequence& s = sequence();
  auto created = Tracker::create(TrackerConfig{}, CameraModel::ideal(kImage.width, kImage.height),
                                 {.now_ns = &stage_clock, .context = nullptr});
  Tracker& tracker = *created;
  for (int k = 0; k < kWarmupFrames; ++k)
    tracker.process(s.frames[static_cast<std::size_t>(k)], 0);
  Quality q;
  int k = kWarmupFrames;
  for (auto _ : state) {
    const fbpf::core::vision::TrackResult* r = nullptr;
    q.measure(state, [&] { r = &tracker.process(s.frames[static_cast<std::size_t>(k)], k); });
    q.inliers += r->inlier_count;
    for (const auto& f : r->features) {
      if (f.age_frames > 0 && f.inlier) q.add_pair(k, f.prev_raw_px, f.raw_px);
    }
    ++k;
  }
  q.report(state);
}
BENCHMARK(BM_fbpf_tracker)
    ->Iterations(kMeasuredFrames)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// The straightforward pipeline, in the paper's order: track the previous frame's fresh corners
// into this frame, test them with F-RANSAC, then detect this frame's corners.
void BM_baseline_opencv(benchmark::State& state) {
  const Sequence& s = sequence();
  std::vector<cv::Point2f> corners;
  std::vector<cv::Point2f> next;
  std::vector<std::uint8_t> status;
  std::vector<float> err;
  auto frame = [&](int k, Quality* q) {
    const cv::Mat& cur = s.frames[static_cast<std::size_t>(k)];
    if (k > 0 && !corners.empty()) {
      cv::calcOpticalFlowPyrLK(s.frames[static_cast<std::size_t>(k - 1)], cur, corners, next,
                               status, err);
      std::vector<cv::Point2f> p0;
      std::vector<cv::Point2f> p1;
      for (std::size_t i = 0; i < corners.size(); ++i) {
        if (status[i]) {
          p0.push_back(corners[i]);
          p1.push_back(next[i]);
        }
      }
      if (p0.size() >= 8) {
        std::vector<std::uint8_t> mask;
        cv::findFundamentalMat(p0, p1, cv::FM_RANSAC, 1.0, 0.99, mask);
        if (q) {
          for (std::size_t i = 0; i < mask.size(); ++i) {
            if (!mask[i]) continue;
            q->inliers += 1;
            q->add_pair(k, p0[i], p1[i]);
          }
        }
      }
    }
    cv::goodFeaturesToTrack(cur, corners, 100, 0.01, 10.0);
  };
  for (int k = 0; k < kWarmupFrames; ++k)
    frame(k, nullptr);
  Quality q;
  int k = kWarmupFrames;
  for (auto _ : state) {
    q.measure(state, [&] { frame(k, nullptr); });
    ++k;
  }
  // Quality from a separate untimed pass over the same frames (the timed loop stays lean).
  corners.clear();
  Quality quality;
  for (int j = 0; j < kWarmupFrames + kMeasuredFrames; ++j) {
    frame(j, j >= kWarmupFrames ? &quality : nullptr);
  }
  q.inliers = quality.inliers;
  q.errors_px = std::move(quality.errors_px);
  q.report(state);
}
BENCHMARK(BM_baseline_opencv)
    ->Iterations(kMeasuredFrames)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// The two hottest kernels of the tracker with their AVX2 version (arg 1, where the CPU has it)
// and the portable one (arg 0), side by side: the corner strength map of one frame, and
// Lucas-Kanade of 100 corners over the pyramid with the tracker's window.
struct KernelInput {
  fbpf::core::vision::ImagePyramid a;
  fbpf::core::vision::ImagePyramid b;
  std::vector<cv::Point2f> corners;
  fbpf::core::vision::LkParams lk{.window_width_px = 21, .window_height_px = 21};
};

const KernelInput& kernel_input() {
  static const KernelInput k = [] {
    KernelInput in;
    const int border = fbpf::core::vision::LucasKanade::border_px(in.lk);
    in.a.allocate(kImage, in.lk.max_level, border);
    in.b.allocate(kImage, in.lk.max_level, border);
    in.a.build(sequence().frames[0]);
    in.b.build(sequence().frames[1]);
    cv::goodFeaturesToTrack(sequence().frames[0], in.corners, 100, 0.01, 10.0);
    return in;
  }();
  return k;
}

bool use_avx2_or_skip(benchmark::State& state, bool available, const auto& disable) {
  if (state.range(0) == 0) {
    disable();
    return true;
  }
  if (!available) state.SkipWithError("this CPU has no AVX2");
  return available;
}

void BM_corner_strength(benchmark::State& state) {
  const KernelInput& in = kernel_input();
  fbpf::core::vision::CornerDetector detector;
  detector.allocate(kImage, {}, 0, 100);
  if (!use_avx2_or_skip(state, detector.uses_avx2(), [&] { detector.disable_avx2(); })) return;
  for (auto _ : state) {
    detector.compute_strength(in.a.level(0));
    benchmark::DoNotOptimize(detector.max_strength());
  }
}
BENCHMARK(BM_corner_strength)
    ->Arg(1)
    ->Arg(0)
    ->Apply(fbpf::bench::median_of<5, benchmark::kMicrosecond>);

void BM_lucas_kanade(benchmark::State& state) {
  const KernelInput& in = kernel_input();
  fbpf::core::vision::LucasKanade lk;
  lk.allocate(in.lk);
  if (!use_avx2_or_skip(state, lk.uses_avx2(), [&] { lk.disable_avx2(); })) return;
  std::vector<cv::Point2f> to(in.corners.size());
  std::vector<std::uint8_t> ok(in.corners.size());
  for (auto _ : state) {
    std::copy(in.corners.begin(), in.corners.end(), to.begin());
    lk.track(in.a, in.b, in.corners, to, ok);
    benchmark::DoNotOptimize(to.data());
  }
}
BENCHMARK(BM_lucas_kanade)
    ->Arg(1)
    ->Arg(0)
    ->Apply(fbpf::bench::median_of<5, benchmark::kMicrosecond>);

}  // namespace

int main(int argc, char** argv) {
  return fbpf::bench::run_interleaved_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    using fbpf::bench::counter;
    const double fbpf_p50 = counter(f, "BM_fbpf_tracker/iterations:300/manual_time", "p50_ms");
    const double fbpf_p99 = counter(f, "BM_fbpf_tracker/iterations:300/manual_time", "p99_ms");
    const double fbpf_allocs =
        counter(f, "BM_fbpf_tracker/iterations:300/manual_time", "allocs_per_frame");
    const double base_p50 = counter(f, "BM_baseline_opencv/iterations:300/manual_time", "p50_ms");
    using fbpf::bench::real_ns;
    const double strength = real_ns(f, "BM_corner_strength/1");
    const double lk = real_ns(f, "BM_lucas_kanade/1");
    char line[400];
    std::snprintf(line, sizeof line,
                  "fbpf_p50_ms=%.3f fbpf_p99_ms=%.3f baseline_p50_ms=%.3f speedup_p50=%.2f "
                  "fbpf_allocs_per_frame=%.2f strength_us=%.1f strength_avx2_speedup=%.2f "
                  "lk_100_us=%.1f lk_avx2_speedup=%.2f",
                  fbpf_p50, fbpf_p99, base_p50, base_p50 / fbpf_p50, fbpf_allocs, strength / 1e3,
                  real_ns(f, "BM_corner_strength/0") / strength, lk / 1e3,
                  real_ns(f, "BM_lucas_kanade/0") / lk);
    return std::string(line);
  });
}
