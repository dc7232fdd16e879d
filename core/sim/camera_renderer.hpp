// The downward camera of the simulated vehicle: renders the floor as the camera would see it at
// a pose (height and attitude), through the tracker's lens model (vision::CameraModel: the
// calibration's Kannala–Brandt fisheye or pinhole), then the photometric effects of an analog
// camera: vignetting, sensor noise, optional defocus blur and interlacing (the odd field exposed
// half a frame later than the even one). The floor is a plane, so undistorted image coordinates map
// to floor coordinates by one homography per pose: rendering precomputes the undistorted ray of
// every 8th pixel of a row (the span nodes) once, and per frame maps the nodes exactly by the
// homography, interpolates linearly between them, and samples the floor bilinearly. Thread context:
// a CameraRenderer is thread-bound (it owns its scratch and noise state); build one per trial
// thread. It only reads the FloorMap and its RenderGeometry (shared, immutable).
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
#include "core/vision/camera_model.hpp"

namespace fbpf::core::sim {

using Mat3 = Eigen::Matrix3d;

struct PhotometricOptions {
  double noise_sigma = 2.5;    // sensor noise, grey levels, re-drawn every frame
  double gain = 1.0;           // exposure gain on the floor's grey level
  double vignetting = 0.25;    // relative fall-off at the image corner (0 = none)
  double blur_sigma_px = 0.0;  // Gaussian defocus; 0 = off
  // kInterlaced: two fields woven, the odd rows from the pose half a frame later; else
  // kProgressive (no other field).
  vision::Field field = vision::Field::kProgressive;
};

// Checks every option's range; the error names the option ("noise_sigma").
[[nodiscard]] Expected<void> validate(const PhotometricOptions& photometric);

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

// What a camera's lens and exposure fix for every frame it renders: the undistorted ray of each
// span node (every 8th pixel of a row and its last), each span's floor footprint and each pixel's
// vignetting gain. Solving the rays is most of a renderer's set-up (about 100 ms at 720x480):
// build one per camera and exposure and share it between the renderers of all trials.
// Thread context: immutable after create(); any thread may read it.
class RenderGeometry {
 public:
  // The lens is the tracker's (vision::CameraModel); only `photometric`'s gain and vignetting
  // enter the tables. Fails for an image side beyond 4096 pixels or bad options.
  [[nodiscard]] static Expected<std::shared_ptr<const RenderGeometry>> create(
      const vision::CameraModel& camera, const PhotometricOptions& photometric);

  [[nodiscard]] const vision::CameraModel& camera() const { return camera_; }
  [[nodiscard]] double gain() const { return gain_; }
  [[nodiscard]] double vignetting() const { return vignetting_; }

 private:
  friend class CameraRenderer;
  RenderGeometry(const vision::CameraModel& camera, const PhotometricOptions& photometric);

  vision::CameraModel camera_;
  double gain_;        // the exposure the vignetting table holds
  double vignetting_;  // (PhotometricOptions)
  // The rays are needed only where the mapping is exact: at span nodes. Per row `nodes_per_row_`
  // entries (padded to whole vectors), undistorted normalized coordinates, NaN where the lens
  // model has no ray (no comparison passes NaN).
  int nodes_per_row_ = 0;
  std::vector<float> node_ray_x_;
  std::vector<float> node_ray_y_;
  // 16·log2 of a span's floor footprint (at its first pixel, the larger axis) at unit height,
  // level camera: the pyramid level is this plus 16·log2(height / resolution), over 16.
  std::vector<std::int16_t> span_log16_;
  std::vector<std::uint16_t> vignette_q8_;  // per pixel: gain × fall-off, fixed point ×256
};

class CameraRenderer {
 public:
  // A renderer of the camera and exposure `geometry` was built for (`photometric`'s gain and
  // vignetting must be the geometry's); `noise_seed` seeds its sensor noise.
  static Expected<CameraRenderer> create(std::shared_ptr<const RenderGeometry> geometry,
                                         const PhotometricOptions& photometric,
                                         std::uint64_t noise_seed);
  // The same with a geometry of its own (for a single renderer; trials share one instead).
  static Expected<CameraRenderer> create(const vision::CameraModel& camera,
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

  [[nodiscard]] const vision::CameraModel& camera() const { return geometry_->camera(); }
  [[nodiscard]] const PhotometricOptions& photometric() const { return photometric_; }

 private:
  CameraRenderer(std::shared_ptr<const RenderGeometry> geometry,
                 const PhotometricOptions& photometric, std::uint64_t noise_seed);
  void render_rows(const FloorMap& floor, const CameraPose& pose, int first_row, int row_step,
                   cv::Mat& out) const;

  std::shared_ptr<const RenderGeometry> geometry_;
  PhotometricOptions photometric_;
  bool use_avx2_ = false;  // the rows' AVX2 version (the same pixels), where the CPU has it
  // A long table of noise samples, split into its positive and negative parts so that adding
  // it is two saturating 8-bit operations (exact: one part is 0 at every sample).
  cv::Mat noise_plus_;
  cv::Mat noise_minus_;
  std::mt19937_64 rng_;
  cv::Mat blur_scratch_;
};

}  // namespace fbpf::core::sim
