#include "core/adapters/pose_input.hpp"

namespace fbpf::core::adapters {

control::PoseInput pose_input(const MocapPose& pose) {
  control::PoseInput out;
  out.valid = pose.tracking_valid;
  out.stamp_ns = pose.has_mid_exposure ? pose.t_mid_exposure_ns : pose.t_receive_ns;
  out.position_m = {pose.p_world_m[0], pose.p_world_m[1], pose.p_world_m[2]};
  // Eigen's constructor takes w first; MocapPose stores x, y, z, w.
  out.q_world_body = Eigen::Quaterniond(pose.q_world_body[3], pose.q_world_body[0],
                                        pose.q_world_body[1], pose.q_world_body[2]);
  return out;
}

}  // namespace fbpf::core::adapters
