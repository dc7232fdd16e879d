// Motion capture as the vehicle's pose source sees it: samples of the truth state at a fixed
// rate, each with position and attitude noise, delivered after a latency as the same
// core::MocapPose the NatNet driver publishes (core/common/mocap_pose.hpp): mid-exposure =
// capture time, receive = capture + latency.
// Thread context: thread-bound (one per trial); no allocation after create().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "core/common/expected.hpp"
#include "core/common/mocap_pose.hpp"
#include "core/sim/quadrotor.hpp"

namespace fbpf::core::sim {

struct MocapOptions {
  double rate_hz = 120.0;
  std::int64_t latency_ns = 8'000'000;  // capture to delivery (Motive's processing + network)
  double position_sigma_m = 0.0005;
  double yaw_sigma_rad = 0.002;  // also of roll and pitch
};

[[nodiscard]] Expected<void> validate(const MocapOptions& options);

class MocapModel {
 public:
  MocapModel(const MocapOptions& options, std::uint64_t seed);

  // Takes a sample of the true state at `t_ns` (the caller calls it at rate_hz).
  void capture(std::int64_t t_ns, const QuadrotorState& truth);
  // The newest sample delivered by `now_ns`; false when none has arrived yet.
  [[nodiscard]] bool latest(std::int64_t now_ns, MocapPose& out) const;

  [[nodiscard]] std::int64_t period_ns() const { return period_ns_; }

 private:
  static constexpr std::size_t kDepth = 64;  // > latency × rate for any sane latency
  MocapOptions options_;
  std::int64_t period_ns_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_{0.0, 1.0};
  std::array<MocapPose, kDepth> ring_{};
  std::size_t count_ = 0;
};

}  // namespace fbpf::core::sim
