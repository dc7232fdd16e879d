// The motion-capture drivers publish core::MocapPose (core/common/mocap_pose.hpp, its one
// owner) into a core::rt::LatestCell for the control thread.
// Thread context: plain value.
#pragma once

#include "core/common/mocap_pose.hpp"

namespace fbpf::drivers::mocap {

using MocapPose = core::MocapPose;

}  // namespace fbpf::drivers::mocap
