// The camera factory: any camera URI (docs/design.md §3) to a Camera, not yet started.
//   v4l2:///dev/v4l/by-id/...   a V4L2 capture device (drivers/camera/v4l2_camera.hpp)
//   file://clip.mp4             a video file, through OpenCV videoio
//   images:///dir/*.png         an image sequence (a directory: every image in it)
//   sim:///run/fbpf/camera.sock the simulator's frame stream (drivers/camera/sim_stream.hpp)
// Query parameters override `options` (drivers/camera/options.hpp).
// Thread context: thread-bound (start-up and tools).
#pragma once

#include <memory>
#include <string_view>

#include "core/common/expected.hpp"
#include "drivers/camera/camera.hpp"
#include "drivers/camera/options.hpp"

namespace fbpf::drivers::camera {

[[nodiscard]] Expected<std::unique_ptr<Camera>> open_camera(std::string_view uri,
                                                            const Options& options = {});

}  // namespace fbpf::drivers::camera
