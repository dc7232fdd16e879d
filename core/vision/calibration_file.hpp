// Calibration files people already have, read into CameraParams (docs/vision.md §8):
// - OpenCV's YAML or XML (cv::FileStorage, `%YAML:1.0` / `<?xml`), as calibrateCamera samples and
//   fbpf's own files write it: parse_opencv_calibration (camera_model.hpp).
// - ROS `camera_calibration` / `camera_info` YAML (the file `cameracalibrator` saves and
//   camera_info_manager reads): image_width, image_height, camera_matrix.data (row-major 3×3),
//   distortion_model plumb_bob (k1 k2 p1 p2 k3), rational_polynomial (k1 k2 p1 p2 k3 k4 k5 k6) or
//   equidistant (k1 k2 k3 k4: cv::fisheye's), distortion_coefficients.data.
// - A Kalibr camchain (`camchain.yaml`, `camchain-imucam.yaml`): cam0's camera_model pinhole,
//   intrinsics [fu, fv, pu, pv], resolution [w, h], distortion_model radtan (k1 k2 p1 p2),
//   equidistant (k1..k4) or none, distortion_coeffs. Another camera by its key: `camera`.
// The format is told from the text. Anything unreadable is an error that names the source and
// the formats this reads, and the key at fault where there is one. `text` is the file's content
// (core does no I/O); `source` names it in errors.
// Thread context: any (start-up; allocates).
#pragma once

#include <string_view>

#include "core/common/expected.hpp"
#include "core/vision/camera_model.hpp"

namespace fbpf::core::vision {

enum class CalibrationFormat : std::uint8_t { kOpenCv, kRos, kKalibr };

[[nodiscard]] const char* to_string(CalibrationFormat format);

struct CalibrationFile {
  CameraParams params;
  CalibrationFormat format = CalibrationFormat::kOpenCv;
};

// `camera`: the Kalibr camera to take (cam0 when empty); ignored by the other formats.
[[nodiscard]] Expected<CalibrationFile> parse_calibration(std::string_view text,
                                                          std::string_view source,
                                                          std::string_view camera = {});

}  // namespace fbpf::core::vision
