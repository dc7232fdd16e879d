// CRTP encoding and the radio path: encoding one legacy setpoint plus one external pose (the
// control thread's work per tick; target <= 200 ns), and one packet round trip through the
// real libusb against the fake Crazyradio (umockdev; not the real dongle's timing: it measures
// the driver's own overhead plus the fake's socket hop). Re-executes itself under
// umockdev-wrapper when the preload is missing.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "bench/summary.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "drivers/radio/radio_link.hpp"
#include "drivers/radio/radio_worker.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"

namespace {

namespace crtp = fbpf::core::proto::crtp;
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
  for (auto _ : state) {
    failures +=
        (*link)->exchange(sp, radio::monotonic_ns()).error == radio::LinkError::kNone ? 0 : 1;
  }
  state.counters["failures"] = static_cast<double>(failures);
}
BENCHMARK(BM_fake_roundtrip)->Iterations(300)->Unit(benchmark::kMicrosecond)->UseRealTime();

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
    const double roundtrip_us =
        fbpf::bench::real_ns(f, "BM_fake_roundtrip/iterations:300/real_time") / 1000.0;
    char line[128];
    std::snprintf(line, sizeof line, "encode_ns=%.1f fake_roundtrip_us=%.1f", encode_ns,
                  roundtrip_us);
    return std::string(line);
  });
}
