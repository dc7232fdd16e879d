// Mapping of horizontal directions between the body frame and the image of a downward camera,
// from T = K [R | t] (the paper's §II). Only directions are mapped: t does not enter.
// Thread context: immutable after create(); every member is reentrant.
#pragma once

#include <Eigen/Core>

#include "core/common/expected.hpp"
#include "core/fbpf/params.hpp"

namespace fbpf::core::pf {

// The camera's mounting for a Crazyflie with the camera under it, looking down, the top of
// the image towards the nose. Body frame: x forward, y left, z up (the Crazyflie's). Camera:
// x = image u (right), y = image v (down), z = optical axis. Rows are the camera axes in body
// coordinates: u = −y_body, v = −x_body, optical axis = −z_body.
[[nodiscard]] Eigen::Matrix3d downward_camera_rotation();

class ImageBodyMap {
 public:
  // K: camera matrix (fx, skew, cx; 0, fy, cy; 0, 0, 1), non-square pixels allowed.
  // R_camera_body: rotation taking body vectors to camera coordinates.
  // Fails when K is not an upper-triangular camera matrix with positive focal lengths, when R is
  // not a rotation, or when the mounting makes horizontal directions degenerate in the image
  // (optical axis horizontal).
  static Expected<ImageBodyMap> create(const Eigen::Matrix3d& K,
                                       const Eigen::Matrix3d& R_camera_body);

  // The image of a horizontal body direction (v_x, v_y, 0): the first two components of
  // K·R·(v_x, v_y, 0)ᵀ, whose homogeneous third coordinate is set to 0 (the paper, eq. 2).
  // Not normalized. Zero in, zero out.
  [[nodiscard]] Vec2 body_to_image(const Vec2& v_body) const;

  // The horizontal body direction whose image is `v_image`: the inverse of body_to_image().
  [[nodiscard]] Vec2 image_to_body(const Vec2& v_image) const;

  // The optical centre p_o = (c_x, c_y), the default p_c.
  [[nodiscard]] Vec2 optical_centre_px() const { return optical_centre_px_; }

 private:
  ImageBodyMap(const Eigen::Matrix2d& forward, const Vec2& optical_centre_px);

  Eigen::Matrix2d body_to_image_;  // the upper-left 2×2 block of K·R
  Eigen::Matrix2d image_to_body_;
  Vec2 optical_centre_px_;
};

}  // namespace fbpf::core::pf
