// The motion-capture driver's output: one rigid body's pose per frame, in fbpf's world frame
// (right-handed, Z up, metres), published into a core::rt::LatestCell for the control thread.
// Trivially copyable (the cell copies it bytewise). Thread context: plain value.
#pragma once

#include <cstdint>
#include <type_traits>

namespace fbpf::drivers::mocap {

struct MocapPose {
  std::int32_t frame_number = 0;  // the server's frame counter
  std::int32_t body_id = 0;       // Motive Streaming ID
  bool tracking_valid = false;    // Motive tracked the body in this frame
  float mean_error_m = 0.0F;      // marker fit residual
  double p_world_m[3] = {0.0, 0.0, 0.0};
  double q_world_body[4] = {0.0, 0.0, 0.0, 1.0};  // x, y, z, w
  std::int64_t t_receive_ns = 0;                  // CLOCK_MONOTONIC when the datagram was received
  // CLOCK_MONOTONIC of the cameras' mid-exposure, from the server's stamp through the echo
  // clock mapping; only when has_mid_exposure (a synchronized clock and a non-zero stamp).
  bool has_mid_exposure = false;
  std::int64_t t_mid_exposure_ns = 0;
  // Server-side latencies from the stamps (NatNet 3.0+); NaN-free: valid flags say.
  bool has_system_latency = false;
  float system_latency_s = 0.0F;
  bool has_software_latency = false;
  float software_latency_s = 0.0F;
};
static_assert(std::is_trivially_copyable_v<MocapPose>);

}  // namespace fbpf::drivers::mocap
