// The one motion-capture measurement: a rigid body's pose in fbpf's world frame (right-handed,
// z up, metres; q_world_body rotates body vectors into the world) with its stamps. The NatNet
// driver publishes it (drivers/mocap/natnet, after the axis conversion of the wire-level rigid
// body, proto::natnet::RigidBody in core/proto/natnet/messages.hpp); the simulator's motion
// capture produces the same type (core/sim/mocap.hpp). Both reach the controller through one
// adapter (core/adapters/pose_input.hpp). Trivially copyable: a core::rt::LatestCell copies it
// bytewise.
// Thread context: plain value.
#pragma once

#include <cstdint>
#include <type_traits>

namespace fbpf::core {

struct MocapPose {
  std::int32_t frame_number = 0;  // the server's frame counter
  std::int32_t body_id = 0;       // Motive Streaming ID
  bool tracking_valid = false;    // Motive tracked the body in this frame
  float mean_error_m = 0.0F;      // marker fit residual
  double p_world_m[3] = {0.0, 0.0, 0.0};
  double q_world_body[4] = {0.0, 0.0, 0.0, 1.0};  // x, y, z, w
  std::int64_t t_receive_ns = 0;  // when the datagram was received (CLOCK_MONOTONIC; sim: delivery)
  // When the cameras' mid-exposure was, on the same clock: from the server's stamp through the
  // echo clock mapping (a synchronized clock and a non-zero stamp), or the simulator's capture
  // time; only when has_mid_exposure.
  bool has_mid_exposure = false;
  std::int64_t t_mid_exposure_ns = 0;
  // Server-side latencies from the stamps (NatNet 3.0+); NaN-free: valid flags say.
  bool has_system_latency = false;
  float system_latency_s = 0.0F;
  bool has_software_latency = false;
  float software_latency_s = 0.0F;
};
static_assert(std::is_trivially_copyable_v<MocapPose>);

}  // namespace fbpf::core
