// A generated floor frame for the demo of `fbpf field`: a textured carpet along the left and
// bottom of a 720×480 view and a plain, noisy floor towards the top right, as in the paper's
// Fig. 3 (goal towards the feature-poor zone).
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace fbpf::tool {

// 8-bit grey, 720×480, the same for the same seed.
[[nodiscard]] cv::Mat make_demo_floor_frame(std::uint64_t seed = 1);

}  // namespace fbpf::tool
