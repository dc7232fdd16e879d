#include "core/sim/mocap.hpp"

#include <cmath>

namespace fbpf::core::sim {

Expected<void> validate(const MocapOptions& o) {
  if (!(o.rate_hz >= 1.0 && o.rate_hz <= 1000.0)) {
    return make_error("mocap rate must be in [1, 1000] Hz", "rate_hz");
  }
  const double depth_ns = 1e9 / o.rate_hz * 60.0;
  if (o.latency_ns < 0 || static_cast<double>(o.latency_ns) > depth_ns) {
    return make_error("mocap latency must be >= 0 and below 60 sample periods", "latency_ms");
  }
  if (!(o.position_sigma_m >= 0.0 && o.yaw_sigma_rad >= 0.0)) {
    return make_error("mocap noise must be >= 0");
  }
  return {};
}

MocapModel::MocapModel(const MocapOptions& options, std::uint64_t seed)
    : options_(options),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / options.rate_hz))),
      rng_(seed) {}

void MocapModel::capture(std::int64_t t_ns, const QuadrotorState& truth) {
  MocapSample& s = ring_[count_ % kDepth];
  s.capture_t_ns = t_ns;
  for (int i = 0; i < 3; ++i) {
    s.position_m[i] = truth.position_m[i] + options_.position_sigma_m * unit_(rng_);
  }
  s.yaw_rad = truth.yaw_rad + options_.yaw_sigma_rad * unit_(rng_);
  s.roll_rad = truth.roll_rad + options_.yaw_sigma_rad * unit_(rng_);
  s.pitch_rad = truth.pitch_rad + options_.yaw_sigma_rad * unit_(rng_);
  ++count_;
}

bool MocapModel::latest(std::int64_t now_ns, MocapSample& out) const {
  const std::size_t kept = count_ < kDepth ? count_ : kDepth;
  for (std::size_t back = 1; back <= kept; ++back) {
    const MocapSample& s = ring_[(count_ - back) % kDepth];
    if (s.capture_t_ns + options_.latency_ns <= now_ns) {
      out = s;
      return true;
    }
  }
  return false;
}

}  // namespace fbpf::core::sim
