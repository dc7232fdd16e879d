// Motive's axis convention to fbpf's world (right-handed, Z up).
//
// Motive streams right-handed Y-up by default. The rotation that takes Y-up coordinates to
// Z-up ones, keeping handedness, is R = +90° about X = [[1,0,0],[0,0,-1],[0,1,0]]:
// p_zup = R·p_yup = (x, −z, y). Motive's up (+Y) becomes +Z; Motive's +Z becomes −Y.
// An orientation q maps body vectors into Motive's world: v_yup = q·v_body·q*. Expressing
// both the world and the body's own axes in the Z-up convention (v' = R·v, with r the
// quaternion of R) gives q' = r·q·r*: the vector part rotated by R, the scalar kept, so
// q' = (qx, −qz, qy, qw), and a body at rest in Motive's default pose still has the
// identity. This is mocap_optitrack's conversion for NatNet ≥ 2.0 (a proper rotation; its
// 1.7 branch is a reflection and is not reproduced). With UpAxis::kZUp (Motive's streaming
// "Up Axis" set to Z) poses pass unchanged. Thread context: pure functions.
#pragma once

#include "core/proto/natnet/types.hpp"
#include "drivers/mocap/natnet/natnet_options.hpp"

namespace fbpf::drivers::mocap::natnet {

inline void to_world(UpAxis axis, const core::proto::natnet::Vec3& p,
                     const core::proto::natnet::Quat& q, double p_world_m[3],
                     double q_world_body[4]) {
  const auto x = static_cast<double>(p.x);
  const auto y = static_cast<double>(p.y);
  const auto z = static_cast<double>(p.z);
  if (axis == UpAxis::kYUp) {
    p_world_m[0] = x;
    p_world_m[1] = -z;
    p_world_m[2] = y;
    q_world_body[0] = static_cast<double>(q.x);
    q_world_body[1] = -static_cast<double>(q.z);
    q_world_body[2] = static_cast<double>(q.y);
    q_world_body[3] = static_cast<double>(q.w);
  } else {
    p_world_m[0] = x;
    p_world_m[1] = y;
    p_world_m[2] = z;
    q_world_body[0] = static_cast<double>(q.x);
    q_world_body[1] = static_cast<double>(q.y);
    q_world_body[2] = static_cast<double>(q.z);
    q_world_body[3] = static_cast<double>(q.w);
  }
}

}  // namespace fbpf::drivers::mocap::natnet
