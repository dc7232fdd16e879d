#include "core/sim/mocap.hpp"

#include <cmath>

#include <Eigen/Geometry>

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
  MocapPose& s = ring_[count_ % kDepth];
  s.frame_number = static_cast<std::int32_t>(count_);
  s.tracking_valid = true;
  s.has_mid_exposure = true;
  s.t_mid_exposure_ns = t_ns;
  s.t_receive_ns = t_ns + options_.latency_ns;
  for (int i = 0; i < 3; ++i) {
    s.p_world_m[i] = truth.position_m[i] + options_.position_sigma_m * unit_(rng_);
  }
  const double yaw = truth.yaw_rad + options_.yaw_sigma_rad * unit_(rng_);
  const double roll = truth.roll_rad + options_.yaw_sigma_rad * unit_(rng_);
  const double pitch = truth.pitch_rad + options_.yaw_sigma_rad * unit_(rng_);
  const Eigen::Quaterniond q(rotation_from_euler(roll, pitch, yaw));
  s.q_world_body[0] = q.x();
  s.q_world_body[1] = q.y();
  s.q_world_body[2] = q.z();
  s.q_world_body[3] = q.w();
  ++count_;
}

bool MocapModel::latest(std::int64_t now_ns, MocapPose& out) const {
  const std::size_t kept = count_ < kDepth ? count_ : kDepth;
  for (std::size_t back = 1; back <= kept; ++back) {
    const MocapPose& s = ring_[(count_ - back) % kDepth];
    if (s.t_receive_ns <= now_ns) {
      out = s;
      return true;
    }
  }
  return false;
}

}  // namespace fbpf::core::sim
