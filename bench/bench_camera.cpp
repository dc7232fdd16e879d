// The camera's per-frame cost: YUYV -> luma for 720x480 (SIMD and the plain loop, side by side)
// and the whole V4L2 capture path (DQBUF until EAGAIN, luma extraction, QBUF) against the fake
// capture card behind umockdev (tests/drivers/camera/fake_v4l2_device.hpp), unpaced and without
// drawing content so that the fake's own work stays out of the figure. umockdev's ioctl round
// trips over its socket are included: on a real card an ioctl costs ~1 us, so the figure is an
// upper bound of the capture thread's cost.
// capture_overhead_us = capture path per frame minus the YUYV conversion measured in the same run,
// both as CPU time.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "bench/summary.hpp"
#include "drivers/camera/luma_convert.hpp"
#include "drivers/camera/open_camera.hpp"
#include "tests/drivers/camera/fake_v4l2_device.hpp"

namespace {

namespace cam = fbpf::drivers::camera;

constexpr int kWidthPx = 720;
constexpr int kHeightPx = 480;

std::vector<std::uint8_t> yuyv_frame() {
  std::vector<std::uint8_t> f(static_cast<std::size_t>(kWidthPx * 2 * kHeightPx));
  for (std::size_t i = 0; i < f.size(); ++i)
    f[i] = static_cast<std::uint8_t>(i * 7);
  return f;
}

// One 720x480 YUYV frame (or, with every other row, one field) to luma by `convert`.
using LumaConvert = void (*)(const std::uint8_t*, int, std::uint8_t*, int, int, int);
void convert_bench(benchmark::State& state, LumaConvert convert, int src_stride_bytes, int rows) {
  const auto src = yuyv_frame();
  std::vector<std::uint8_t> dst(static_cast<std::size_t>(kWidthPx * rows));
  for (auto _ : state) {
    convert(src.data(), src_stride_bytes, dst.data(), kWidthPx, kWidthPx, rows);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
}

void BM_yuyv_to_luma(benchmark::State& state) {
  convert_bench(state, cam::yuyv_to_luma, 2 * kWidthPx, kHeightPx);
}
BENCHMARK(BM_yuyv_to_luma)->Apply(fbpf::bench::median_of<5, benchmark::kMicrosecond>);

void BM_yuyv_to_luma_scalar(benchmark::State& state) {
  convert_bench(state, cam::yuyv_to_luma_scalar, 2 * kWidthPx, kHeightPx);
}
BENCHMARK(BM_yuyv_to_luma_scalar)->Apply(fbpf::bench::median_of<5, benchmark::kMicrosecond>);

void BM_yuyv_field(benchmark::State& state) {
  convert_bench(state, cam::yuyv_to_luma, 4 * kWidthPx, kHeightPx / 2);
}
BENCHMARK(BM_yuyv_field)->Apply(fbpf::bench::median_of<5, benchmark::kMicrosecond>);

void BM_capture_fake(benchmark::State& state) {
  if (!fbpf::test::FakeV4l2Device::preload_active()) {
    state.SkipWithError("not under umockdev's preload");
    return;
  }
  fbpf::test::FakeV4l2Config config;
  config.rate_hz = 0.0;
  config.fill_content = false;
  auto fake = fbpf::test::FakeV4l2Device::create(config);
  auto camera = cam::open_camera(fake->uri());
  if (!camera || !(*camera)->start()) {
    state.SkipWithError("cannot stream from the fake");
    return;
  }
  for (auto _ : state) {
    cam::FrameView frame;
    if ((*camera)->next(frame, 1'000'000'000) != cam::Status::kFrame) {
      state.SkipWithError((*camera)->last_error());
      break;
    }
    (*camera)->release(frame);
  }
  state.counters["superseded"] = static_cast<double>((*camera)->stats().superseded);
  (*camera)->stop();
}
BENCHMARK(BM_capture_fake)->MinTime(0.5)->Apply(fbpf::bench::median_of<3, benchmark::kMicrosecond>);

// One ioctl round trip through umockdev's preload and socket (VIDIOC_QUERYCAP), for scale.
void BM_umockdev_ioctl(benchmark::State& state) {
  if (!fbpf::test::FakeV4l2Device::preload_active()) {
    state.SkipWithError("not under umockdev's preload");
    return;
  }
  auto fake = fbpf::test::FakeV4l2Device::create({});
  const int fd = ::open(fake->dev_path().c_str(), O_RDWR | O_NONBLOCK);
  for (auto _ : state) {
    v4l2_capability cap{};
    benchmark::DoNotOptimize(::ioctl(fd, VIDIOC_QUERYCAP, &cap));
  }
  ::close(fd);
}
BENCHMARK(BM_umockdev_ioctl)->Unit(benchmark::kMicrosecond)->MinTime(0.3);

double cpu_us(const fbpf::bench::Figures& f, const std::string& name) {
  return fbpf::bench::cpu_ns(f, name) / 1e3;
}

}  // namespace

int main(int argc, char** argv) {
  // The capture benchmark needs umockdev's preload: start again under it when it is missing.
  if (!fbpf::test::FakeV4l2Device::preload_active() &&
      std::getenv("FBPF_BENCH_REEXEC") == nullptr) {
    std::string preload = "libumockdev-preload.so.0";
    if (const char* old = std::getenv("LD_PRELOAD")) preload += std::string(":") + old;
    setenv("LD_PRELOAD", preload.c_str(), 1);
    setenv("FBPF_BENCH_REEXEC", "1", 1);
    execv("/proc/self/exe", argv);
    std::perror("bench_camera: re-exec under umockdev");  // carry on without the capture figure
  }
  // CPU time, not wall time: on this shared 2-core VM the wall clock mostly measures other
  // processes (and umockdev's client sleeps while it waits for its socket's reply).
  return fbpf::bench::run_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    const double luma_us = cpu_us(f, "BM_yuyv_to_luma");
    const double capture_us = cpu_us(f, "BM_capture_fake/min_time:0.500");
    const double capture_wall_us = fbpf::bench::real_ns(f, "BM_capture_fake/min_time:0.500") / 1e3;
    char line[320];
    std::snprintf(line, sizeof line,
                  "yuyv_to_luma_us=%.1f capture_overhead_us=%.1f capture_total_us=%.1f "
                  "capture_wall_us=%.1f umockdev_ioctl_us=%.1f umockdev_ioctl_wall_us=%.1f "
                  "yuyv_scalar_us=%.1f yuyv_field_us=%.1f yuyv_to_luma_wall_us=%.1f",
                  luma_us, capture_us - luma_us, capture_us, capture_wall_us,
                  cpu_us(f, "BM_umockdev_ioctl/min_time:0.300"),
                  fbpf::bench::real_ns(f, "BM_umockdev_ioctl/min_time:0.300") / 1e3,
                  cpu_us(f, "BM_yuyv_to_luma_scalar"), cpu_us(f, "BM_yuyv_field"),
                  fbpf::bench::real_ns(f, "BM_yuyv_to_luma") / 1e3);
    return std::string(line);
  });
}
