// CRTP encoding and the radio path: encoding one legacy setpoint plus one external pose (the
// control thread's work per tick; target <= 200 ns), and one packet round trip through the
// real libusb against the fake Crazyradio (umockdev; not the real dongle's timing: it measures
// the driver's own overhead plus the fake's socket hop). Then fbpfd's load (issue 8 point 5):
// the radio thread on the fake while a caller publishes the newest setpoint and the newest
// external pose at 100 Hz each for 3 s; frames over the air per second by kind, acks, setpoints
// and poses never sent (overwritten in their cells, superseded or dropped), the caller's cost
// per call and the time from publish to the bulk OUT reaching the fake. To tell the fake's cost
// from the driver's, one bare usbdevfs ioctl through umockdev is timed and the ioctls per round
// trip are counted. Re-executes itself under umockdev-wrapper when the preload is missing.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "bench/summary.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "core/proto/crtp/log.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/radio_link.hpp"
#include "drivers/radio/radio_worker.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/drivers/radio/radio_traffic.hpp"

namespace {

namespace crtp = fbpf::core::proto::crtp;
namespace platform = fbpf::drivers::platform;
namespace radio = fbpf::drivers::radio;

void BM_encode_setpoint_and_pose(benchmark::State& state) {
  float t = 0.0F;
  for (auto _ : state) {
    t += 0.001F;
    const crtp::Packet sp = crtp::encode_legacy_setpoint({.roll_right_down_deg = t,
                                                          .pitch_nose_down_deg = -t,
                                                          .yaw_rate_cw_dps = 0.5F * t,
                                                          .thrust = 30000});
    const crtp::Packet pose =
        crtp::encode_external_pose({{t, 2.0F * t, 0.5F}, {0.0F, 0.0F, 0.1F * t, 1.0F}});
    benchmark::DoNotOptimize(sp);
    benchmark::DoNotOptimize(pose);
  }
}
BENCHMARK(BM_encode_setpoint_and_pose)->Repetitions(3)->ReportAggregatesOnly(true);

// Decoding one log packet as the link reads it (frame → packet → block id, unwrapped timestamp,
// values): the daemon's block of pm.vbat (float), pm.state (int8), stateEstimate.x/y/z/yaw
// (floats) and supervisor.info (uint16), 23 value bytes.
void BM_decode_log_packet(benchmark::State& state) {
  constexpr crtp::LogType kTypes[] = {
      crtp::LogType::kFloat, crtp::LogType::kInt8,  crtp::LogType::kFloat, crtp::LogType::kFloat,
      crtp::LogType::kFloat, crtp::LogType::kFloat, crtp::LogType::kUint16};
  constexpr double kValues[] = {3.9, 0, 0.25, -1.5, 0.8, 12.0, 0x1B};
  crtp::Packet p = crtp::encode_log_data_header(1, 123456);
  for (std::size_t i = 0; i < std::size(kTypes); ++i) {
    (void)crtp::append_log_value(p, kTypes[i], kValues[i]);
  }
  std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
  const std::size_t frame_size = p.write_frame(frame);
  crtp::LogTimestampUnwrapper unwrap;
  std::array<double, std::size(kTypes)> values{};
  std::int64_t t_ms = 0;
  for (auto _ : state) {
    const auto packet = crtp::packet_from_frame({frame.data(), frame_size});
    const auto data = crtp::decode_log_data(*packet);
    if (!data || !crtp::decode_log_values(*data, kTypes, values)) {
      state.SkipWithError("the log packet did not decode");
      break;
    }
    t_ms = unwrap.unwrap(data->timestamp_ms);
    benchmark::DoNotOptimize(values);
    benchmark::DoNotOptimize(t_ms);
  }
}
BENCHMARK(BM_decode_log_packet)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_fake_roundtrip(benchmark::State& state) {
  if (!fbpf::tests::FakeCrazyradio::available()) {
    state.SkipWithError("no umockdev preload (umockdev-wrapper not found?)");
    return;
  }
  fbpf::tests::FakeCrazyradio fake;
  radio::RadioLinkOptions options;
  options.uri = std::get<radio::RadioUri>(*radio::parse_link_uri("radio://0/80/2M/E7E7E7E7E7"));
  options.timeouts.in_ms = 1000;
  auto link = radio::RadioLink::open(options, 0);
  if (!link) {
    state.SkipWithError(link.error().message.c_str());
    return;
  }
  const crtp::Packet sp = crtp::encode_legacy_setpoint({.thrust = 0});
  std::int64_t failures = 0;
  const fbpf::tests::FakeIoctlCounts before = fake.ioctl_counts();
  for (auto _ : state) {
    failures += (*link)->exchange(sp, platform::now_ns()).error == radio::LinkError::kNone ? 0 : 1;
  }
  const fbpf::tests::FakeIoctlCounts after = fake.ioctl_counts();
  const auto per_exchange = [&](std::uint64_t a, std::uint64_t b) {
    return static_cast<double>(a - b) / static_cast<double>(state.iterations());
  };
  state.counters["failures"] = static_cast<double>(failures);
  state.counters["ioctls"] = per_exchange(after.total, before.total);
  state.counters["empty_reaps"] = per_exchange(after.empty_reaps, before.empty_reaps);
}
BENCHMARK(BM_fake_roundtrip)->Iterations(300)->Unit(benchmark::kMicrosecond)->UseRealTime();

// One usbdevfs ioctl that the fake answers at once, through umockdev's socket: the fake's floor
// per ioctl, which libusb pays several times per transfer.
void BM_fake_ioctl(benchmark::State& state) {
  if (!fbpf::tests::FakeCrazyradio::available()) {
    state.SkipWithError("no umockdev preload (umockdev-wrapper not found?)");
    return;
  }
  fbpf::tests::FakeCrazyradio fake;
  const int fd = open(fbpf::tests::FakeCrazyradio::device_node(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    state.SkipWithError("cannot open the fake's device node");
    return;
  }
  std::uint32_t caps = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ioctl(fd, USBDEVFS_GET_CAPABILITIES, &caps));
  }
  close(fd);
}
BENCHMARK(BM_fake_ioctl)->Iterations(1000)->Unit(benchmark::kMicrosecond)->UseRealTime();

// fbpfd's radio load for 3 s: 100 setpoints/s plus 100 external poses/s (both latest value).
// The argument slows every bulk OUT by that many microseconds: with 5000 the link carries fewer
// than the 200 packets/s asked of it, which shows what gives way (older values are overwritten;
// nothing waits behind a queue).
void BM_traffic_100hz(benchmark::State& state) {
  if (!fbpf::tests::FakeCrazyradio::available()) {
    state.SkipWithError("no umockdev preload (umockdev-wrapper not found?)");
    return;
  }
  constexpr int kTicks = 300;
  fbpf::tests::FakeCrazyradio fake({.bulk_out_delay_us = state.range(0)});
  radio::RadioLinkOptions options;
  options.uri = std::get<radio::RadioUri>(*radio::parse_link_uri("radio://0/80/2M/E7E7E7E7E7"));
  auto link = radio::RadioLink::open(options, platform::now_ns());
  if (!link) {
    state.SkipWithError(link.error().message.c_str());
    return;
  }
  radio::RadioWorker worker(std::move(*link));
  if (auto started = worker.start(); !started) {
    state.SkipWithError(started.error().message.c_str());
    return;
  }
  fbpf::tests::TrafficResult r;
  for (auto _ : state) {
    r = fbpf::tests::run_traffic(fake, worker, {.ticks = kTicks});
  }
  worker.stop();
  const radio::LinkStatus& s = r.status;
  const auto rate = [&](double n) { return n / r.duration_s; };
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1000.0; };
  using fbpf::tests::percentile;
  state.counters["setpoint_hz"] = rate(static_cast<double>(r.setpoint_frames));
  state.counters["pose_hz"] = rate(static_cast<double>(r.pose_frames));
  state.counters["null_hz"] = rate(static_cast<double>(r.null_frames));
  state.counters["ack_hz"] = rate(static_cast<double>(r.acks));
  state.counters["no_acks"] = static_cast<double>(s.counters.no_ack + s.counters.timeouts);
  state.counters["overwritten"] = static_cast<double>(s.setpoints_overwritten);
  state.counters["superseded"] = static_cast<double>(s.setpoints_superseded);
  state.counters["pose_drops"] =
      static_cast<double>(s.poses_overwritten + s.poses_superseded + s.poses_dropped);
  state.counters["publish_ns"] = static_cast<double>(percentile(r.publish_ns, 0.5));
  state.counters["publish_p99_ns"] = static_cast<double>(percentile(r.publish_ns, 0.99));
  state.counters["publish_max_ns"] = static_cast<double>(percentile(r.publish_ns, 1.0));
  state.counters["pose_publish_ns"] = static_cast<double>(percentile(r.pose_publish_ns, 0.5));
  state.counters["pose_publish_max_ns"] = static_cast<double>(percentile(r.pose_publish_ns, 1.0));
  state.counters["out_p50_us"] = us(percentile(r.setpoint_out_ns, 0.5));
  state.counters["out_p99_us"] = us(percentile(r.setpoint_out_ns, 0.99));
  state.counters["pose_out_p50_us"] = us(percentile(r.pose_out_ns, 0.5));
  state.counters["pose_out_p99_us"] = us(percentile(r.pose_out_ns, 0.99));
  // The radio thread's own view: publish to the hand-over to the link (excludes the ioctl hop).
  state.counters["age_p99_us"] = us(worker.setpoint_age().quantile_ns(0.99));
  state.counters["ioctls_per_packet"] =
      static_cast<double>(r.ioctls.total) / static_cast<double>(std::max<std::uint64_t>(r.sent, 1));
  state.counters["drained"] = r.drained ? 1.0 : 0.0;
}
BENCHMARK(BM_traffic_100hz)
    ->Arg(0)
    ->Arg(5000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  if (!fbpf::tests::FakeCrazyradio::available() && std::getenv("FBPF_BENCH_REEXEC") == nullptr) {
    setenv("FBPF_BENCH_REEXEC", "1", 1);
    std::vector<char*> args{const_cast<char*>("umockdev-wrapper")};
    args.insert(args.end(), argv, argv + argc);
    args.push_back(nullptr);
    execvp("umockdev-wrapper", args.data());
    std::fprintf(stderr, "bench_radio: umockdev-wrapper not found; the round trip is skipped\n");
  }
  return fbpf::bench::run_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    const double encode_ns = fbpf::bench::real_ns(f, "BM_encode_setpoint_and_pose");
    const double log_decode_ns = fbpf::bench::real_ns(f, "BM_decode_log_packet");
    const std::string roundtrip = "BM_fake_roundtrip/iterations:300/real_time";
    const double roundtrip_us = fbpf::bench::real_ns(f, roundtrip) / 1000.0;
    const double ioctl_us =
        fbpf::bench::real_ns(f, "BM_fake_ioctl/iterations:1000/real_time") / 1000.0;
    const std::string traffic = "BM_traffic_100hz/0/iterations:1/real_time";
    const std::string slow = "BM_traffic_100hz/5000/iterations:1/real_time";
    const auto t = [&](const char* key) { return fbpf::bench::counter(f, traffic, key); };
    const auto sl = [&](const char* key) { return fbpf::bench::counter(f, slow, key); };
    char line[900];
    std::snprintf(
        line, sizeof line,
        "encode_ns=%.1f log_decode_ns=%.1f fake_roundtrip_us=%.1f setpoint_hz=%.1f pose_hz=%.1f "
        "null_hz=%.1f ack_hz=%.1f overwritten=%.0f pose_drops=%.0f publish_ns=%.0f "
        "publish_max_ns=%.0f pose_publish_ns=%.0f out_p50_us=%.0f out_p99_us=%.0f "
        "pose_out_p99_us=%.0f ioctl_us=%.1f roundtrip_ioctls=%.1f "
        "slow_setpoint_hz=%.1f slow_pose_hz=%.1f slow_overwritten=%.0f "
        "slow_pose_drops=%.0f slow_out_p99_us=%.0f slow_pose_out_p99_us=%.0f",
        encode_ns, log_decode_ns, roundtrip_us, t("setpoint_hz"), t("pose_hz"), t("null_hz"),
        t("ack_hz"), t("overwritten") + t("superseded"), t("pose_drops"), t("publish_ns"),
        t("publish_max_ns"), t("pose_publish_ns"), t("out_p50_us"), t("out_p99_us"),
        t("pose_out_p99_us"), ioctl_us, fbpf::bench::counter(f, roundtrip, "ioctls"),
        sl("setpoint_hz"), sl("pose_hz"), sl("overwritten") + sl("superseded"), sl("pose_drops"),
        sl("out_p99_us"), sl("pose_out_p99_us"));
    return std::string(line);
  });
}
