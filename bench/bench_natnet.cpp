// NatNet decode cost: one 3.0 frame with one rigid body and six labeled markers (the shape of
// the real Motive 2.1 capture), and the same content as 4.2. Target: ≤ 1 µs per frame.
#include <cmath>
#include <cstdio>
#include <string>

#include "bench/summary.hpp"
#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/encode.hpp"

namespace {

namespace proto = fbpf::core::proto::natnet;

proto::Datagram one_body_six_markers(const proto::Version& v) {
  proto::FrameOfData f;
  f.frame_number = 162734;
  for (int i = 0; i < 5; ++i) {
    f.legacy_markers.push_back(proto::Vec3{0.1F * static_cast<float>(i), 1.5F, -0.8F});
  }
  proto::RigidBody body;
  body.id = 2;
  body.position_m = proto::Vec3{0.1744466F, 1.4471314F, -0.7343040F};
  body.orientation = proto::Quat{-0.05459423F, 0.5099482F, 0.04370357F, -0.8573577F};
  body.mean_error_m = 0.0005152203F;
  body.params = 1;
  f.rigid_bodies.push_back(body);
  for (int i = 0; i < 6; ++i) {
    f.labeled_markers.push_back(proto::LabeledMarker{
        (2 << 16) | (i + 1), proto::Vec3{0.13F, 1.5F, -0.89F}, 0.021F, 10, 0.0002F});
  }
  f.timestamp_s = 1356.1166666666667;
  f.mid_exposure_ticks = 1416497730518;
  f.data_received_ticks = 1416497745808;
  f.transmit_ticks = 1416497748722;
  proto::Datagram d;
  (void)proto::encode_frame(d, v, f);
  return d;
}

void decode_bench(benchmark::State& state, proto::Version v) {
  const proto::Datagram datagram = one_body_six_markers(v);
  proto::FrameOfData frame;
  for (auto _ : state) {
    auto ok = proto::decode_frame(datagram, v, frame);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(frame.rigid_bodies[0].position_m);
  }
  state.counters["bytes"] = static_cast<double>(datagram.size());
}

void BM_decode_frame_v30(benchmark::State& state) {
  decode_bench(state, proto::Version{3, 0});
}
void BM_decode_frame_v42(benchmark::State& state) {
  decode_bench(state, proto::Version{4, 2});
}
BENCHMARK(BM_decode_frame_v30)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_decode_frame_v42)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_encode_frame_v30(benchmark::State& state) {
  const proto::Version v{3, 0};
  const proto::Datagram datagram = one_body_six_markers(v);
  proto::FrameOfData frame;
  (void)proto::decode_frame(datagram, v, frame);
  proto::Datagram out;
  for (auto _ : state) {
    auto ok = proto::encode_frame(out, v, frame);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_encode_frame_v30)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

int main(int argc, char** argv) {
  return fbpf::bench::run_with_summary(argc, argv, [](const fbpf::bench::Figures& f) {
    using fbpf::bench::cpu_ns;
    // Real time is what the 1 µs target is about; CPU time shows what a shared machine's
    // contention adds.
    char line[200];
    std::snprintf(line, sizeof line,
                  "decode_frame_ns=%.1f decode_frame_cpu_ns=%.1f decode_frame_v42_ns=%.1f "
                  "encode_frame_ns=%.1f",
                  fbpf::bench::real_ns(f, "BM_decode_frame_v30"), cpu_ns(f, "BM_decode_frame_v30"),
                  fbpf::bench::real_ns(f, "BM_decode_frame_v42"),
                  fbpf::bench::real_ns(f, "BM_encode_frame_v30"));
    return std::string(line);
  });
}
