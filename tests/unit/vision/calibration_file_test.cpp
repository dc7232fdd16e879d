// Calibration files in the layouts people already have: ROS camera_info YAML and Kalibr
// camchains beside OpenCV's own, told apart from the text; every unreadable one an error that
// names the file and the formats read, never an exception from inside OpenCV.
#include "core/vision/calibration_file.hpp"

#include <algorithm>
#include <array>
#include <initializer_list>
#include <string>

#include <gtest/gtest.h>

using namespace fbpf::core::vision;

namespace {

// As ROS `cameracalibrator` saves it (ost.yaml) and camera_info_manager reads it.
constexpr const char* kRosPlumbBob = R"(image_width: 752
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [461.6, 0.0, 363.0, 0.0, 460.3, 248.1, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.2917, 0.08228, 0.00005333, -0.0001578, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [461.6, 0.0, 363.0, 0.0, 0.0, 460.3, 248.1, 0.0, 0.0, 0.0, 1.0, 0.0]
)";

// A Kalibr camchain-imucam.yaml: block sequences written compactly under their key, as Kalibr
// writes them (cv::FileStorage cannot read this).
constexpr const char* kKalibr = R"(cam0:
  T_cam_imu:
  - [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975]
  - [0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768]
  - [-0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  camera_model: pinhole
  distortion_coeffs: [0.01, -0.002, 0.0003, -0.00004]
  distortion_model: equidistant
  intrinsics: [350.0, 349.0, 360.0, 240.0]
  resolution: [720, 480]
)";

fbpf::Expected<CalibrationFile> parse(const std::string& text, const char* camera = "") {
  return parse_calibration(text, "cam.yaml", camera);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

void expect_error(const std::string& text, const std::string& says) {
  const auto r = parse(text);
  ASSERT_FALSE(r) << "accepted: " << text;
  EXPECT_EQ(r.error().message.rfind("cam.yaml", 0), 0U) << "names the file: " << r.error().message;
  EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
}

// The parameters a layout is expected to give, all at once (CameraParams compares whole).
CameraParams params(LensModel lens, int width, int height, std::array<double, 4> k_matrix,
                    std::initializer_list<double> distortion) {
  CameraParams p;
  p.lens = lens;
  p.width_px = width;
  p.height_px = height;
  p.fx_px = k_matrix[0];
  p.fy_px = k_matrix[1];
  p.cx_px = k_matrix[2];
  p.cy_px = k_matrix[3];
  std::copy(distortion.begin(), distortion.end(), p.distortion.begin());
  p.distortion_count = static_cast<int>(distortion.size());
  return p;
}

}  // namespace

TEST(CalibrationFile, RosCameraInfoPlumbBob) {
  const auto r = parse(kRosPlumbBob);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->format, CalibrationFormat::kRos);
  EXPECT_EQ(r->params, params(LensModel::kPinholeRadTan, 752, 480, {461.6, 460.3, 363.0, 248.1},
                              {-0.2917, 0.08228, 0.00005333, -0.0001578, 0.0}));
  EXPECT_TRUE(CameraModel::create(r->params));
}

// ROS's other two models: the plumb_bob file with another model and its coefficients.
TEST(CalibrationFile, RosEquidistantAndRationalPolynomial) {
  const struct {
    const char* model;
    const char* data;
    LensModel lens;
    int count;
  } cases[] = {{"equidistant", "[0.1, 0.01, 0.0, 0.0]", LensModel::kFisheyeKannalaBrandt, 4},
               {"rational_polynomial", "[0.1, 0.01, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0]",
                LensModel::kPinholeRadTan, 8}};
  for (const auto& c : cases) {
    const std::string text = replaced(replaced(kRosPlumbBob, "plumb_bob", c.model),
                                      "[-0.2917, 0.08228, 0.00005333, -0.0001578, 0.0]", c.data);
    const auto r = parse(text);
    ASSERT_TRUE(r) << c.model << ": " << r.error().message;
    EXPECT_EQ(r->params.lens, c.lens) << c.model;
    EXPECT_EQ(r->params.distortion_count, c.count) << c.model;
  }
}

TEST(CalibrationFile, KalibrCamchainCam0AndAnotherCameraByName) {
  const auto r = parse(kKalibr);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->format, CalibrationFormat::kKalibr);
  EXPECT_EQ(r->params,
            params(LensModel::kPinholeRadTan, 752, 480, {458.654, 457.296, 367.215, 248.375},
                   {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));

  const auto cam1 = parse(kKalibr, "cam1");
  ASSERT_TRUE(cam1) << cam1.error().message;
  EXPECT_EQ(cam1->params.lens, LensModel::kFisheyeKannalaBrandt);
  EXPECT_EQ(cam1->params.width_px, 720);

  const auto cam2 = parse(kKalibr, "cam2");
  ASSERT_FALSE(cam2);
  EXPECT_NE(cam2.error().message.find("no camera \"cam2\""), std::string::npos)
      << cam2.error().message;
}

TEST(CalibrationFile, OpenCvFilesStillGoThroughFileStorage) {
  const std::string opencv = R"(%YAML:1.0
---
image_width: 720
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 400., 0., 360., 0., 400., 240., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
)";
  const auto r = parse(opencv);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->format, CalibrationFormat::kOpenCv);
  EXPECT_DOUBLE_EQ(r->params.fx_px, 400.0);
}

TEST(CalibrationFile, WhatCannotBeReadSaysWhatWasExpected) {
  expect_error("[arena]\nname = \"paper\"\n", "Kalibr camchain");
  expect_error("image_width: 640\n", "not a calibration");
  expect_error("cam0: [1, 2\n", "not readable YAML");
  expect_error(replaced(kRosPlumbBob, "image_width: 752", "image_width: 1e20"), "image_width");
  expect_error(replaced(kRosPlumbBob, "image_height: 480", "image_height: -4"), "image_height");
  expect_error(replaced(kRosPlumbBob, "461.6, 0.0, 363.0", "461.6, 0.0"), "camera_matrix.data");
  expect_error(replaced(kRosPlumbBob, "461.6, 0.0, 363.0", "nan, 0.0, 363.0"),
               "not a finite number");
  expect_error(replaced(kRosPlumbBob, "plumb_bob", "fov"), "distortion_model \"fov\"");
  expect_error(replaced(kRosPlumbBob, "0.0001578, 0.0]", "0.0001578, 0.0, 0.1, 0.2]"),
               "takes 4 or 5 coefficients");
  expect_error(replaced(kKalibr, "camera_model: pinhole", "camera_model: omni"),
               "cam0.camera_model: \"omni\"");
  expect_error(replaced(kKalibr, "resolution: [752, 480]", "resolution: [752]"), "cam0.resolution");
  expect_error(replaced(kRosPlumbBob, "461.6, 0.0, 363.0", "-461.6, 0.0, 363.0"), "(ros)");
}
