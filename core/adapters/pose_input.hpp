// core::MocapPose (the motion-capture measurement, core/common/mocap_pose.hpp) → the
// controller's PoseInput (core/control/setpoint.hpp). Both are in fbpf's world frame, so this
// converts representation only: the stamp is the cameras' mid-exposure when known, else the
// receive time (later than the exposure by the transport: conservative for the staleness
// checks); a body Motive did not track gives an invalid input.
// Thread context: pure function, reentrant; no allocation.
#pragma once

#include "core/common/mocap_pose.hpp"
#include "core/control/setpoint.hpp"

namespace fbpf::core::adapters {

[[nodiscard]] control::PoseInput pose_input(const MocapPose& pose);

}  // namespace fbpf::core::adapters
