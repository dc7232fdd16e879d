// The downward camera of the simulated vehicle: renders the floor as the camera would see it at
// a pose (height and attitude), with the lens of a calibration (Kannala–Brandt fisheye or
// pinhole), then the photometric effects of an analog camera: vignetting, sensor noise, optional
// defocus blur and interlacing (the odd field exposed half a frame later than the even one).
// The floor is a plane, so undistorted image coordinates map to floor coordinates by one
// homography per pose: rendering precomputes the undistorted ray of every 8th pixel of a row
// (the span nodes) once, and per frame maps the nodes exactly by the homography, interpolates
// linearly between them, and samples the floor bilinearly.
// Thread context: a CameraRenderer is thread-bound (it owns its scratch and noise state); build
// one per trial thread. It only reads the FloorMap.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/common/expected.hpp"
#include "core/sim/floor_map.hpp"

namespace fbpf::core::sim {

using Mat3 = Eigen::Matrix3d;

enum class LensModel { kPinhole, kFisheye };

// A camera calibration as OpenCV writes it. Fisheye: Kannala–Brandt, r = θ(1 + k1θ² + k2θ⁴ +
// k3θ⁶ + k4θ⁸) with distortion = {k1, k2, k3, k4}. Pinhole: radial-tangential {k1, k2, p1, p2,
// k3}.
struct CameraIntrinsics {
  LensModel model = LensModel::kFisheye;
  int width_px = 720;
  int height_px = 480;
  double fx = 344.0;
  double fy = 344.0;
  double cx = 359.5;
  double cy = 239.5;
  std::vector<double> distortion;
};

// The pixel of a point given in camera coordinates (x right, y down, z along the optical axis);
// fails (returns false) for points behind the camera.
[[nodiscard]] bool project(const CameraIntrinsics& k, const Eigen::Vector3d& p_camera,
                           Eigen::Vector2d& pixel);

// Undistorted normalized coordinates (x/z, y/z) of a pixel's ray; false where the lens model
// cannot be inverted (beyond 90° from the axis).
[[nodiscard]] bool unproject(const CameraIntrinsics& k, const Eigen::Vector2d& pixel,
                             Eigen::Vector2d& normalized);

struct PhotometricOptions {
  double noise_sigma = 2.5;    // sensor noise, grey levels, re-drawn every frame
  double gain = 1.0;           // exposure gain on the floor's grey level
  double vignetting = 0.25;    // relative fall-off at the image corner (0 = none)
  double blur_sigma_px = 0.0;  // Gaussian defocus; 0 = off
  bool interlaced = false;     // odd rows from the pose half a frame later
};

// Where the camera is: its centre in the world and R_world_camera (columns: camera axes in
// world coordinates).
struct CameraPose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Mat3 R_world_camera = Mat3::Identity();
};

// The camera's pose for a vehicle at `position_m` with attitude R_world_body and the camera
// mounted with R_camera_body (core/fbpf's downward_camera_rotation() for fbpf's vehicle); the
// camera sits at the vehicle's centre.
[[nodiscard]] CameraPose camera_pose(const Eigen::Vector3d& position_m, const Mat3& R_world_body,
                                     const Mat3& R_camera_body);

class CameraRenderer {
 public:
  static Expected<CameraRenderer> create(const CameraIntrinsics& intrinsics,
                                         const PhotometricOptions& photometric,
                                         std::uint64_t noise_seed);

  // Renders one frame into `out` (8-bit grey, width × height; reallocated only on the first
  // call). `odd_field` is used for the odd rows when interlacing is on; otherwise ignored.
  // Pixels whose ray misses the floor (above the horizon) read 0. Each pixel samples the floor
  // pyramid level matching its footprint (bilinear within the level). No allocation after the
  // first call.
  void render(const FloorMap& floor, const CameraPose& pose, const CameraPose& odd_field,
              cv::Mat& out);

  // Whether rendering runs its AVX2 version (where the CPU has AVX2; the same pixels bit for
  // bit); tests and benchmarks turn it off to compare.
  [[nodiscard]] bool uses_avx2() const { return use_avx2_; }
  void disable_avx2() { use_avx2_ = false; }

  [[nodiscard]] const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  [[nodiscard]] const PhotometricOptions& photometric() const { return photometric_; }

 private:
  CameraRenderer(const CameraIntrinsics& intrinsics, const PhotometricOptions& photometric,
                 std::uint64_t noise_seed);
  void render_rows(const FloorMap& floor, const CameraPose& pose, int first_row, int row_step,
                   cv::Mat& out) const;

  // What the calibration and the exposure fix for the image: the same for every renderer of
  // one camera, so built once per process and shared (read-only) by the trials' renderers.
  struct Geometry {
    // The rays are needed only where the mapping is exact: at span nodes (every 8th pixel of a
    // row and its last). Per row `nodes_per_row` entries (padded to whole vectors), undistorted
    // normalized coordinates, NaN where the lens model has no ray (no comparison passes NaN).
    int nodes_per_row = 0;
    std::vector<float> node_ray_x;
    std::vector<float> node_ray_y;
    // 16·log2 of a span's floor footprint (at its first pixel, the larger axis) at unit height,
    // level camera: the pyramid level is this plus 16·log2(height / resolution), over 16.
    std::vector<std::int16_t> span_log16;
    std::vector<std::uint16_t> vignette_q8;  // per pixel: gain × fall-off, fixed point ×256
  };
  static std::shared_ptr<const Geometry> shared_geometry(const CameraIntrinsics& intrinsics,
                                                         const PhotometricOptions& photometric);
  static Geometry build_geometry(const CameraIntrinsics& intrinsics,
                                 const PhotometricOptions& photometric);

  CameraIntrinsics intrinsics_;
  PhotometricOptions photometric_;
  bool use_avx2_ = false;  // the rows' AVX2 version (the same pixels), where the CPU has it
  std::shared_ptr<const Geometry> geometry_;
  // A long table of noise samples, split into its positive and negative parts so that adding
  // it is two saturating 8-bit operations (exact: one part is 0 at every sample).
  cv::Mat noise_plus_;
  cv::Mat noise_minus_;
  std::mt19937_64 rng_;
  cv::Mat blur_scratch_;
};

}  // namespace fbpf::core::sim
