// Where the camera model comes from: an OpenCV calibration file (YAML or XML, as
// cv::calibrateCamera / cv::fisheye::calibrate tools write), a TOML file with a [camera_model]
// table, or the configuration's own [vision] calibration / [camera_model].
// Thread context: thread-bound (start-up and tools).
#pragma once

#include <filesystem>

#include "core/common/expected.hpp"
#include "core/vision/camera_model.hpp"
#include "daemon/common/config.hpp"

namespace fbpf::config {

// Reads a calibration file: .yaml, .yml, .xml (also .yaml.gz etc.) through cv::FileStorage;
// .toml through the configuration loader's [camera_model] table.
[[nodiscard]] Expected<core::vision::CameraModel> load_camera_model(
    const std::filesystem::path& path);

// The configuration's camera model: [vision] calibration when set, else [camera_model], else
// an ideal pinhole for `width_px` × `height_px` (undistorted = raw).
[[nodiscard]] Expected<core::vision::CameraModel> camera_model_from(const VisionConfig& vision,
                                                                    int width_px, int height_px);

}  // namespace fbpf::config
