#include "core/fbpf/image_body_map.hpp"

#include <cmath>

#include <Eigen/LU>

namespace fbpf::core::pf {

namespace {
constexpr double kRotationTolerance = 1e-6;
// A 2×2 block this close to singular would turn a small image direction into a huge body one.
constexpr double kMinConditionDeterminant = 1e-9;
}  // namespace

Eigen::Matrix3d downward_camera_rotation() {
  Eigen::Matrix3d r;
  r << 0.0, -1.0, 0.0,  //
      -1.0, 0.0, 0.0,   //
      0.0, 0.0, -1.0;
  return r;
}

Expected<ImageBodyMap> ImageBodyMap::create(const Eigen::Matrix3d& K,
                                            const Eigen::Matrix3d& R_camera_body) {
  if (!K.allFinite() || !R_camera_body.allFinite()) {
    return make_error("camera matrix and mounting rotation must be finite");
  }
  if (!(K(0, 0) > 0.0 && K(1, 1) > 0.0) || K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 ||
      K(2, 2) != 1.0) {
    return make_error("camera matrix must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  const Eigen::Matrix3d should_be_identity = R_camera_body * R_camera_body.transpose();
  if (!should_be_identity.isIdentity(kRotationTolerance) ||
      std::abs(R_camera_body.determinant() - 1.0) > kRotationTolerance) {
    return make_error("mounting rotation R_camera_body is not a rotation matrix");
  }
  const Eigen::Matrix3d kr = K * R_camera_body;
  const Eigen::Matrix2d forward = kr.topLeftCorner<2, 2>();
  const double det = forward.determinant();
  const double scale = forward.cwiseAbs().maxCoeff();
  if (std::abs(det) <= kMinConditionDeterminant * scale * scale) {
    return make_error(
        "camera mounting is degenerate: horizontal body directions do not span the image plane "
        "(is the optical axis horizontal?)");
  }
  return ImageBodyMap(forward, Vec2(K(0, 2), K(1, 2)));
}

ImageBodyMap::ImageBodyMap(const Eigen::Matrix2d& forward, const Vec2& optical_centre_px)
    : body_to_image_(forward),
      image_to_body_(forward.inverse()),
      optical_centre_px_(optical_centre_px) {}

Vec2 ImageBodyMap::body_to_image(const Vec2& v_body) const {
  return body_to_image_ * v_body;
}

Vec2 ImageBodyMap::image_to_body(const Vec2& v_image) const {
  return image_to_body_ * v_image;
}

}  // namespace fbpf::core::pf
