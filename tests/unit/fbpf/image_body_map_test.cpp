#include "core/fbpf/image_body_map.hpp"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/fbpf/field_map.hpp"

namespace fbpf::core::pf {
namespace {

Eigen::Matrix3d camera(double fx, double fy, double cx, double cy) {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

TEST(ImageBodyMap, DownwardCameraNoseIsImageUp) {
  const auto map =
      ImageBodyMap::create(camera(208.0, 208.0, 360.0, 240.0), downward_camera_rotation()).value();
  // Forward (+x body) is image up (−v); left (+y body) is image left (−u).
  const Vec2 forward = map.body_to_image({1.0, 0.0}).normalized();
  EXPECT_NEAR(forward.x(), 0.0, 1e-12);
  EXPECT_NEAR(forward.y(), -1.0, 1e-12);
  const Vec2 left = map.body_to_image({0.0, 1.0}).normalized();
  EXPECT_NEAR(left.x(), -1.0, 1e-12);
  EXPECT_NEAR(left.y(), 0.0, 1e-12);
  EXPECT_EQ(map.optical_centre_px(), Vec2(360.0, 240.0));
}

TEST(ImageBodyMap, RoundTripWithNonSquarePixelsAndTilt) {
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                               Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const auto map =
      ImageBodyMap::create(camera(300.0, 150.0, 360.0, 120.0), tilt * downward_camera_rotation())
          .value();
  for (int i = 0; i < 36; ++i) {
    const Vec2 body(std::cos(i * 0.17), std::sin(i * 0.17));
    const Vec2 back = map.image_to_body(map.body_to_image(body));
    EXPECT_NEAR((back - body).norm(), 0.0, 1e-12);
  }
  // Non-square pixels stretch directions: a 45° body direction is not 45° in the image.
  const auto square = ImageBodyMap::create(camera(300.0, 300.0, 0, 0), downward_camera_rotation());
  const auto tall = ImageBodyMap::create(camera(300.0, 150.0, 0, 0), downward_camera_rotation());
  const Vec2 a = square->body_to_image({1.0, 1.0});
  const Vec2 b = tall->body_to_image({1.0, 1.0});
  EXPECT_NEAR(std::abs(a.x() / a.y()), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(b.x() / b.y()), 2.0, 1e-12);
}

TEST(ImageBodyMap, RejectsDegenerateMounts) {
  // Optical axis horizontal (camera looking forward): body x maps onto the optical axis.
  Eigen::Matrix3d forward_looking;
  forward_looking << 0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0;
  EXPECT_FALSE(ImageBodyMap::create(camera(200, 200, 0, 0), forward_looking).has_value());
  EXPECT_FALSE(ImageBodyMap::create(camera(-1, 200, 0, 0), downward_camera_rotation()).has_value());
  EXPECT_FALSE(
      ImageBodyMap::create(camera(200, 200, 0, 0), 2.0 * downward_camera_rotation()).has_value());
}

TEST(FieldMap, GridAndZones) {
  const auto field = PotentialField::create({.lambda = 0.1}).value();
  // Features only on the left: at p_c on the right of them with the goal to the right, the
  // field pulls back left strongly enough to beat λ = 0.1: feature-friendly.
  std::vector<Feature> features;
  features.reserve(40);
  for (int i = 0; i < 40; ++i) {
    features.push_back({{20.0 + (i % 4) * 10.0, 40.0 + i * 10.0}, true});
  }
  FieldMap map;
  compute_field_map(field, features, {1.0, 0.0}, {.width_px = 720, .height_px = 480, .step_px = 40},
                    map);
  EXPECT_EQ(map.columns, 18);
  EXPECT_EQ(map.rows, 12);
  ASSERT_EQ(map.cells.size(), 18U * 12U);
  EXPECT_EQ(map.cells[0].pc_px, Vec2(20.0, 20.0));
  const auto& far_right = map.cells[6 * 18 + 17];
  EXPECT_FALSE(far_right.goal_friendly);
  // Left of every feature, the pull and the goal agree: goal-friendly.
  features.clear();
  for (int i = 0; i < 40; ++i) {
    features.push_back({{700.0, 40.0 + i * 10.0}, true});
  }
  compute_field_map(field, features, {1.0, 0.0}, {.width_px = 720, .height_px = 480, .step_px = 40},
                    map);
  EXPECT_TRUE(map.cells[6 * 18 + 0].goal_friendly);
}

}  // namespace
}  // namespace fbpf::core::pf
