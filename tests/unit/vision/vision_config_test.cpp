// The [vision] and [camera_model] configuration tables, and calibration files.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "daemon/common/camera_calibration.hpp"
#include "daemon/common/config.hpp"
#include "tests/support/config_errors.hpp"

namespace fbpf::config {
namespace {

using core::vision::FeaturePolicy;
using core::vision::Field;
using core::vision::InlierModel;

TEST(VisionConfig, ShippedFileParsesToTheDefaults) {
  const auto c = load_config(FBPF_SOURCE_DIR "/config/fbpf.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  const core::vision::TrackerConfig d;
  const auto& t = c->vision.tracker;
  EXPECT_EQ(t.max_features, d.max_features);
  EXPECT_DOUBLE_EQ(t.min_eigen_floor, d.min_eigen_floor);
  EXPECT_EQ(t.policy, d.policy);
  EXPECT_EQ(t.model, d.model);
  EXPECT_EQ(t.homography_solver, d.homography_solver);
  EXPECT_EQ(t.lk_window_px, d.lk_window_px);
  EXPECT_DOUBLE_EQ(t.fb_max_error_px, d.fb_max_error_px);
  EXPECT_DOUBLE_EQ(t.ransac_confidence, d.ransac_confidence);
  EXPECT_EQ(t.ransac_seed, d.ransac_seed);
  EXPECT_EQ(t.field, d.field);
  EXPECT_EQ(t.localization.min_inliers, d.localization.min_inliers);
  EXPECT_EQ(t.localization.frames, d.localization.frames);
  EXPECT_TRUE(c->vision.calibration_file.empty());
  EXPECT_FALSE(c->vision.camera.has_value());
}

TEST(VisionConfig, ReadsKeysAndCameraModel) {
  const auto c = parse_config(R"(
[vision]
max_features = 150
policy = "refresh"
refresh_every_frames = 5
selection = "grid"
model = "auto"
field = "odd"
fb_max_error_px = 0
calibration = "cam.yaml"
[camera_model]
model = "fisheye"
width_px = 720
height_px = 480
fx_px = 230
fy_px = 210
cx_px = 360
cy_px = 240
k1 = 0.01
k4 = -0.002
)",
                              "v.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  const auto& t = c->vision.tracker;
  EXPECT_EQ(t.max_features, 150);
  EXPECT_EQ(t.policy, FeaturePolicy::kRefresh);
  EXPECT_EQ(t.refresh_every_frames, 5);
  EXPECT_EQ(t.selection, core::vision::FeatureSelection::kGrid);
  EXPECT_EQ(t.model, InlierModel::kAuto);
  EXPECT_EQ(t.field, Field::kBottom);
  EXPECT_DOUBLE_EQ(t.fb_max_error_px, 0.0);
  EXPECT_EQ(c->vision.calibration_file, "cam.yaml");
  ASSERT_TRUE(c->vision.camera.has_value());
  EXPECT_EQ(c->vision.camera->lens, core::vision::LensModel::kFisheyeKannalaBrandt);
  EXPECT_EQ(c->vision.camera->distortion_count, 4);
  EXPECT_DOUBLE_EQ(c->vision.camera->distortion[3], -0.002);
  EXPECT_DOUBLE_EQ(c->vision.camera->fy_px, 210.0);
}

using config::testing::expect_error;

TEST(VisionConfig, ErrorsNameFileLineAndKey) {
  expect_error("[vision]\npolicy = \"lazy\"\n",
               "cfg.toml:2: vision.policy: \"lazy\" is not one of: paper, refresh, persistent");
  expect_error("[vision]\nlk_window_px = 20\n", "cfg.toml:2: vision.lk_window_px: 20 must be odd");
  expect_error("[vision]\nmax_features = 0\n",
               "cfg.toml:2: vision.max_features: 0 is out of range: must be in [1, 2000]");
  expect_error(
      "[vision]\npersistent_min_tracks = 120\n",
      "cfg.toml:2: vision.persistent_min_tracks: 120 is out of range: must be in [0, 100]");
  expect_error("[vision]\nmodel = \"fundamental\"\nhomography_solver = \"opencv_magsac\"\n",
               "cfg.toml:3: vision.homography_solver: opencv_magsac applies to model = homography "
               "only");
  expect_error("[vision]\nransac_confidence = 1\n",
               "cfg.toml:2: vision.ransac_confidence: 1 is out of range: must be in (0, 1)");
  expect_error("[vision]\nquality = 0.1\n", "cfg.toml:2: vision.quality: unknown key");
  expect_error("[camera_model]\nfx_px = -3\n",
               "cfg.toml:2: camera_model.fx_px: -3 is out of range: must be in (0, inf]");
  expect_error("[camera_model]\nmodel = \"fisheye\"\np1 = 0.1\n",
               "cfg.toml:3: camera_model.p1: unknown key");
}

TEST(VisionConfig, LoadsCalibrationFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "fbpf_vision_config_test";
  std::filesystem::create_directories(dir);
  const cv::Mat k = (cv::Mat_<double>(3, 3) << 400, 0, 350, 0, 380, 230, 0, 0, 1);
  const cv::Mat d = (cv::Mat_<double>(1, 5) << -0.2, 0.05, 0.001, 0.0, 0.01);
  for (const char* name : {"cam.yaml", "cam.xml"}) {
    const auto path = dir / name;
    {
      cv::FileStorage fs(path.string(), cv::FileStorage::WRITE);
      fs << "image_width" << 720 << "image_height" << 480 << "camera_matrix" << k
         << "distortion_coefficients" << d;
    }
    const auto model = load_camera_model(path);
    ASSERT_TRUE(model.has_value()) << model.error().message;
    EXPECT_DOUBLE_EQ(model->params().fy_px, 380.0);
    EXPECT_EQ(model->params().distortion_count, 5);
  }
  const auto toml = dir / "cam.toml";
  std::ofstream(toml) << "[camera_model]\nfx_px = 300\nfy_px = 320\n";
  const auto from_toml = load_camera_model(toml);
  ASSERT_TRUE(from_toml.has_value()) << from_toml.error().message;
  EXPECT_DOUBLE_EQ(from_toml->params().fy_px, 320.0);
  std::ofstream(dir / "none.toml") << "[vision]\nmax_features = 50\n";
  EXPECT_FALSE(load_camera_model(dir / "none.toml").has_value());
  EXPECT_FALSE(load_camera_model(dir / "missing.yaml").has_value());

  VisionConfig vision;
  const auto ideal = camera_model_from(vision, 640, 360);
  ASSERT_TRUE(ideal.has_value());
  EXPECT_EQ(ideal->width_px(), 640);
  vision.calibration_file = (dir / "cam.yaml").string();
  EXPECT_DOUBLE_EQ(camera_model_from(vision, 640, 360)->params().fx_px, 400.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace fbpf::config
