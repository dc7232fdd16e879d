// MocapPose → PoseInput and TrackResult → VisionInput.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "core/adapters/pose_input.hpp"
#include "core/adapters/vision_input.hpp"

namespace fbpf::core::adapters {
namespace {

MocapPose yawed_pose(double yaw_rad) {
  MocapPose m;
  m.tracking_valid = true;
  m.p_world_m[0] = 1.0;
  m.p_world_m[1] = -2.0;
  m.p_world_m[2] = 0.5;
  m.q_world_body[0] = 0.0;
  m.q_world_body[1] = 0.0;
  m.q_world_body[2] = std::sin(yaw_rad / 2.0);
  m.q_world_body[3] = std::cos(yaw_rad / 2.0);
  m.t_receive_ns = 5'000'000;
  return m;
}

TEST(PoseInputAdapter, KeepsTheWorldFrameAndTheQuaternionOrder) {
  const control::PoseInput p = pose_input(yawed_pose(std::numbers::pi / 2.0));
  EXPECT_TRUE(p.valid);
  EXPECT_EQ(p.position_m, Eigen::Vector3d(1.0, -2.0, 0.5));
  // Body x of a vehicle yawed +90° (counter-clockwise) points along world +y.
  const Eigen::Vector3d nose = p.q_world_body * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(nose.y(), 1.0, 1e-12);
  EXPECT_NEAR(nose.x(), 0.0, 1e-12);
  EXPECT_FALSE(p.has_velocity);
}

TEST(PoseInputAdapter, StampIsMidExposureWhenKnownElseReceive) {
  MocapPose m = yawed_pose(0.0);
  EXPECT_EQ(pose_input(m).stamp_ns, 5'000'000);
  m.has_mid_exposure = true;
  m.t_mid_exposure_ns = 1'000'000;
  EXPECT_EQ(pose_input(m).stamp_ns, 1'000'000);
}

TEST(PoseInputAdapter, UntrackedBodyIsNoPose) {
  MocapPose m = yawed_pose(0.0);
  m.tracking_valid = false;
  EXPECT_FALSE(pose_input(m).valid);
}

vision::TrackedFeature feature(float u, float v, int age, bool inlier) {
  vision::TrackedFeature f;
  f.undistorted_px = {u, v};
  f.age_frames = age;
  f.inlier = inlier;
  return f;
}

TEST(VisionInputAdapter, TakesTheTrackedFeaturesWithTheirInlierFlags) {
  vision::TrackResult r;
  r.stamp_ns = 42;
  r.inlier_count = 1;
  r.features = {feature(10.0F, 20.0F, 3, true), feature(30.0F, 40.0F, 1, false),
                feature(50.0F, 60.0F, 0, false)};  // new this frame: not in the paper's set
  VisionFrame frame;
  EXPECT_FALSE(frame.input().valid);
  frame.reserve(8);
  frame.assign(r);
  const control::VisionInput in = frame.input();
  EXPECT_TRUE(in.valid);
  EXPECT_EQ(in.stamp_ns, 42);
  EXPECT_EQ(in.inlier_count, 1U);
  ASSERT_EQ(in.features.size(), 2U);
  EXPECT_EQ(in.features[0].p_px, pf::Vec2(10.0, 20.0));  // u, v order kept
  EXPECT_TRUE(in.features[0].inlier);
  EXPECT_FALSE(in.features[1].inlier);
}

TEST(VisionInputAdapter, NeverGrowsPastItsReserve) {
  vision::TrackResult r;
  for (int i = 0; i < 10; ++i) {
    r.features.push_back(feature(static_cast<float>(i), 0.0F, 1, true));
  }
  VisionFrame frame;
  frame.reserve(4);
  const std::size_t capacity = frame.features().capacity();
  frame.assign(r);
  EXPECT_EQ(frame.features().size(), capacity);
  EXPECT_EQ(frame.features().capacity(), capacity);
}

}  // namespace
}  // namespace fbpf::core::adapters
