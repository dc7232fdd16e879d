// Camera model of the downward camera: pinhole with radial-tangential distortion (OpenCV's
// k1 k2 p1 p2 [k3 [k4 k5 k6]]) or fisheye Kannala-Brandt (cv::fisheye's k1..k4), non-square
// pixels, and the model of one field of an interlaced frame.
//
// Coordinates: "raw" pixels are where a point appears in the image the camera delivers;
// "normalized" coordinates are x/z, y/z of the undistorted ray; "undistorted" pixels are the
// normalized coordinates through the same K (an ideal pinhole with the camera's fx, fy, cx, cy).
// Points are undistorted one by one (never whole frames); nothing here allocates.
// Thread context: any (a CameraModel is immutable after create()).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include <opencv2/core/types.hpp>

#include "core/common/expected.hpp"
#include "core/vision/field.hpp"

namespace fbpf::core::vision {

enum class LensModel : std::uint8_t {
  kPinholeRadTan,         // OpenCV's default model, cv::undistortPoints
  kFisheyeKannalaBrandt,  // equidistant + k1..k4 polynomial, cv::fisheye
};
// The lens models' names in the configuration file ([camera_model] model), in LensModel's order.
inline constexpr std::array<const char*, 2> kLensModelNames{"pinhole", "fisheye"};

constexpr std::size_t kMaxDistortionCoefficients = 8;

struct CameraParams {
  LensModel lens = LensModel::kPinholeRadTan;
  int width_px = 720;
  int height_px = 480;
  // Intrinsics in pixels; fx and fy differ for non-square pixels (NTSC: fx/fy ≈ 1.1).
  double fx_px = 400.0;
  double fy_px = 400.0;
  double cx_px = 360.0;
  double cy_px = 240.0;
  // OpenCV's order. Radtan: k1 k2 p1 p2 (4), + k3 (5), + k4 k5 k6 rational (8).
  // Fisheye: k1 k2 k3 k4 (exactly 4). Unused entries are 0.
  std::array<double, kMaxDistortionCoefficients> distortion{};
  int distortion_count = 0;

  friend bool operator==(const CameraParams&, const CameraParams&) = default;
};

// Checks sizes, intrinsics (finite, f > 0), and the coefficient count for the lens model.
// The error names the field ("fx_px", "distortion").
[[nodiscard]] Expected<void> validate(const CameraParams& params);

// Parses the YAML or XML that OpenCV's calibration writes (cv::FileStorage): camera_matrix,
// distortion_coefficients, image_width and image_height (or image_size / resolution), and the
// lens model from `model` / `distortion_model` ("pinhole", "radtan", "plumb_bob", "fisheye",
// "equidistant", "kannala_brandt") or `fisheye_model` (non-zero = fisheye); pinhole when none
// is given. `text` is the file's content (core does no I/O); `source` names it in errors.
[[nodiscard]] Expected<CameraParams> parse_opencv_calibration(std::string_view text,
                                                              std::string_view source);

class CameraModel {
 public:
  [[nodiscard]] static Expected<CameraModel> create(const CameraParams& params);
  // A distortion-free pinhole for an image of this size: f = width, centre at the image centre.
  // For clips without calibration (undistorted = raw).
  [[nodiscard]] static CameraModel ideal(int width_px, int height_px);

  [[nodiscard]] const CameraParams& params() const { return params_; }
  [[nodiscard]] int width_px() const { return params_.width_px; }
  [[nodiscard]] int height_px() const { return params_.height_px; }

  // Normalized undistorted -> normalized distorted (the lens), and its inverse (iterative:
  // Gauss-Newton for radtan, Newton on θ for fisheye; converges to < 1e-9 in the image).
  [[nodiscard]] cv::Point2d distort_normalized(cv::Point2d undistorted) const;
  [[nodiscard]] cv::Point2d undistort_normalized(cv::Point2d distorted) const;

  // A point in the camera frame (metres, z forward) to raw pixels. Points with z <= 0 give NaN
  // for the pinhole model; the fisheye model projects any direction but the optical axis' back.
  [[nodiscard]] cv::Point2d project(const cv::Point3d& p_camera_m) const;
  // Raw pixels to the unit ray in the camera frame (z > 0 inside the pinhole's field of view).
  [[nodiscard]] cv::Point3d unproject(cv::Point2d raw_px) const;

  // Raw pixels <-> undistorted pixels (the same K, no distortion).
  [[nodiscard]] cv::Point2d undistort_px(cv::Point2d raw_px) const;
  [[nodiscard]] cv::Point2d distort_px(cv::Point2d undistorted_px) const;
  // Batch form; `out` must be as long as `raw_px`. Allocates nothing.
  void undistort_px(std::span<const cv::Point2f> raw_px, std::span<cv::Point2f> out) const;

  // The model of one field (height/2 rows) of an interlaced frame: a field pixel (u, v_f) is the
  // frame pixel (u, 2·v_f + parity), so fy_f = fy/2 and cy_f = (cy − parity)/2; fx, cx and the
  // distortion are unchanged (parity 0 for Field::kTop, 1 for kBottom). Any other field
  // (whole frames) returns this model.
  [[nodiscard]] CameraModel field(Field field) const;
  // Field pixel row <-> frame pixel row for `field` (identity unless kTop or kBottom).
  [[nodiscard]] static double field_to_frame_v(double v_field_px, Field field);
  [[nodiscard]] static double frame_to_field_v(double v_frame_px, Field field);

 private:
  explicit CameraModel(const CameraParams& params) : params_(params) {}
  CameraParams params_;
};

}  // namespace fbpf::core::vision
