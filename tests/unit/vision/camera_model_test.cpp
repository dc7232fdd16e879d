#include "core/vision/camera_model.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace fbpf::core::vision {
namespace {

CameraParams radtan_params(int count) {
  CameraParams p;
  p.fx_px = 420.0;  // non-square pixels
  p.fy_px = 381.5;
  p.cx_px = 355.2;
  p.cy_px = 244.9;
  const double d[8] = {-0.28, 0.07, 1.2e-3, -6e-4, 0.012, 0.05, -0.01, 0.004};
  for (int i = 0; i < count; ++i)
    p.distortion[static_cast<std::size_t>(i)] = d[i];
  p.distortion_count = count;
  return p;
}

CameraParams fisheye_params() {
  CameraParams p;
  p.lens = LensModel::kFisheyeKannalaBrandt;
  p.fx_px = 230.0;
  p.fy_px = 209.0;
  p.cx_px = 362.0;
  p.cy_px = 238.5;
  const double d[4] = {-0.012, 0.031, -0.018, 0.004};
  for (int i = 0; i < 4; ++i)
    p.distortion[static_cast<std::size_t>(i)] = d[i];
  p.distortion_count = 4;
  return p;
}

cv::Mat k_of(const CameraParams& p) {
  return (cv::Mat_<double>(3, 3) << p.fx_px, 0, p.cx_px, 0, p.fy_px, p.cy_px, 0, 0, 1);
}

cv::Mat d_of(const CameraParams& p) {
  cv::Mat d(1, p.distortion_count, CV_64F);
  for (int i = 0; i < p.distortion_count; ++i)
    d.at<double>(i) = p.distortion[static_cast<std::size_t>(i)];
  return d;
}

// Rays up to `max_angle_rad` from the axis, on a spiral.
std::vector<cv::Point3d> rays(double max_angle_rad, int n = 200) {
  std::vector<cv::Point3d> out;
  for (int i = 0; i < n; ++i) {
    const double theta = max_angle_rad * std::sqrt((i + 0.5) / n);
    const double phi = 2.39996 * i;
    out.emplace_back(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                     std::cos(theta));
  }
  return out;
}

TEST(CameraModel, RadTanProjectsAsOpenCv) {
  for (int count : {4, 5, 8}) {
    const auto p = radtan_params(count);
    const auto model = CameraModel::create(p);
    ASSERT_TRUE(model.has_value()) << model.error().message;
    const auto points = rays(0.6);
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k_of(p), d_of(p), expected);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const cv::Point2d got = model->project(points[i]);
      EXPECT_NEAR(got.x, expected[i].x, 1e-6) << count;
      EXPECT_NEAR(got.y, expected[i].y, 1e-6) << count;
    }
  }
}

TEST(CameraModel, RadTanUndistortsPointsAsOpenCvAndRoundTrips) {
  const auto p = radtan_params(5);
  const auto model = CameraModel::create(p).value();
  std::vector<cv::Point2d> raw;
  for (int v = 10; v < 480; v += 47) {
    for (int u = 10; u < 720; u += 53)
      raw.emplace_back(u, v);
  }
  std::vector<cv::Point2d> expected;
  cv::undistortPoints(
      raw, expected, k_of(p), d_of(p), cv::noArray(), k_of(p),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const cv::Point2d u = model.undistort_px(raw[i]);
    EXPECT_NEAR(u.x, expected[i].x, 1e-3) << raw[i];
    EXPECT_NEAR(u.y, expected[i].y, 1e-3) << raw[i];
    const cv::Point2d back = model.distort_px(u);
    EXPECT_NEAR(back.x, raw[i].x, 1e-6);
    EXPECT_NEAR(back.y, raw[i].y, 1e-6);
    const cv::Point3d ray = model.unproject(raw[i]);
    const cv::Point2d again = model.project(ray);
    EXPECT_NEAR(again.x, raw[i].x, 1e-6);
    EXPECT_NEAR(again.y, raw[i].y, 1e-6);
  }
}

TEST(CameraModel, FisheyeMatchesOpenCvOutToSixtyDegrees) {
  const auto p = fisheye_params();
  const auto model = CameraModel::create(p).value();
  const auto points = rays(60.0 * CV_PI / 180.0);
  std::vector<cv::Point2d> expected;
  cv::fisheye::projectPoints(points, expected, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k_of(p),
                             d_of(p));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const cv::Point2d got = model.project(points[i]);
    ASSERT_NEAR(got.x, expected[i].x, 1e-6);
    ASSERT_NEAR(got.y, expected[i].y, 1e-6);
    const cv::Point3d ray = model.unproject(got);
    EXPECT_NEAR(ray.x, points[i].x, 1e-9);
    EXPECT_NEAR(ray.y, points[i].y, 1e-9);
    EXPECT_NEAR(ray.z, points[i].z, 1e-9);
  }
  std::vector<cv::Point2d> undistorted;
  cv::fisheye::undistortPoints(expected, undistorted, k_of(p), d_of(p), cv::noArray(), k_of(p));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const cv::Point2d u = model.undistort_px(expected[i]);
    EXPECT_NEAR(u.x, undistorted[i].x, 1e-3);
    EXPECT_NEAR(u.y, undistorted[i].y, 1e-3);
    const cv::Point2d pinhole(p.fx_px * points[i].x / points[i].z + p.cx_px,
                              p.fy_px * points[i].y / points[i].z + p.cy_px);
    EXPECT_NEAR(u.x, pinhole.x, 1e-6);
    EXPECT_NEAR(u.y, pinhole.y, 1e-6);
  }
}

TEST(CameraModel, BatchUndistortAgreesWithSingle) {
  const auto model = CameraModel::create(radtan_params(4)).value();
  std::vector<cv::Point2f> raw = {{10.f, 20.f}, {700.f, 470.f}, {360.f, 240.f}};
  std::vector<cv::Point2f> out(raw.size());
  model.undistort_px(raw, out);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const cv::Point2d one = model.undistort_px(cv::Point2d(raw[i]));
    EXPECT_NEAR(out[i].x, one.x, 1e-3);
    EXPECT_NEAR(out[i].y, one.y, 1e-3);
  }
}

TEST(CameraModel, FieldModelMatchesFrameRows) {
  for (const CameraParams& p : {radtan_params(5), fisheye_params()}) {
    const auto frame = CameraModel::create(p).value();
    for (Field parity : {Field::kTop, Field::kBottom}) {
      const CameraModel field = frame.field(parity);
      EXPECT_EQ(field.height_px(), 240);
      EXPECT_DOUBLE_EQ(field.params().fy_px, p.fy_px / 2.0);
      for (const cv::Point3d& ray : rays(0.5, 40)) {
        const cv::Point2d f = frame.project(ray);
        const cv::Point2d g = field.project(ray);
        EXPECT_NEAR(g.x, f.x, 1e-9);
        EXPECT_NEAR(g.y, CameraModel::frame_to_field_v(f.y, parity), 1e-9);
        EXPECT_NEAR(CameraModel::field_to_frame_v(g.y, parity), f.y, 1e-9);
        const cv::Point3d back = field.unproject(g);
        EXPECT_NEAR(back.x, ray.x, 1e-8);
        EXPECT_NEAR(back.y, ray.y, 1e-8);
      }
    }
  }
}

std::string write_calibration(const CameraParams& p, const char* ext, const char* model_key,
                              const char* model_value) {
  cv::FileStorage fs(ext, cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << p.width_px << "image_height" << p.height_px;
  if (model_key) fs << model_key << model_value;
  fs << "camera_matrix" << k_of(p) << "distortion_coefficients" << d_of(p);
  return fs.releaseAndGetString();
}

TEST(CameraModel, LoadsOpenCvYamlAndXml) {
  const auto p = radtan_params(5);
  for (const char* ext : {".yaml", ".xml"}) {
    const auto parsed = parse_opencv_calibration(write_calibration(p, ext, nullptr, nullptr), ext);
    ASSERT_TRUE(parsed.has_value()) << parsed.error().message;
    EXPECT_EQ(parsed->lens, LensModel::kPinholeRadTan);
    EXPECT_EQ(parsed->width_px, 720);
    EXPECT_EQ(parsed->height_px, 480);
    EXPECT_DOUBLE_EQ(parsed->fx_px, p.fx_px);
    EXPECT_DOUBLE_EQ(parsed->fy_px, p.fy_px);
    EXPECT_DOUBLE_EQ(parsed->cy_px, p.cy_px);
    EXPECT_EQ(parsed->distortion_count, 5);
    EXPECT_DOUBLE_EQ(parsed->distortion[4], p.distortion[4]);
  }
  const auto f = fisheye_params();
  const auto fish =
      parse_opencv_calibration(write_calibration(f, ".yaml", "model", "fisheye"), "f");
  ASSERT_TRUE(fish.has_value()) << fish.error().message;
  EXPECT_EQ(fish->lens, LensModel::kFisheyeKannalaBrandt);
  EXPECT_EQ(fish->distortion_count, 4);
  // OpenCV's calibration sample writes fisheye_model: 1.
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << 720 << "image_height" << 480 << "fisheye_model" << 1 << "camera_matrix"
     << k_of(f) << "distortion_coefficients" << d_of(f);
  const auto sample = parse_opencv_calibration(fs.releaseAndGetString(), "sample.yml");
  ASSERT_TRUE(sample.has_value()) << sample.error().message;
  EXPECT_EQ(sample->lens, LensModel::kFisheyeKannalaBrandt);
}

TEST(CameraModel, BadCalibrationsAreClearErrors) {
  const auto p = radtan_params(4);
  auto error_of = [](const std::string& text) {
    const auto r = parse_opencv_calibration(text, "cam.yaml");
    EXPECT_FALSE(r.has_value());
    return r.has_value() ? std::string() : r.error().message;
  };
  EXPECT_NE(error_of("not a calibration at all {{{").find("cam.yaml"), std::string::npos);
  EXPECT_NE(error_of("%YAML:1.0\n---\nimage_width: 720\nimage_height: 480\n").find("camera_matrix"),
            std::string::npos);
  // issue 18: a size beyond int is refused by name before any conversion (UB before).
  EXPECT_NE(error_of("%YAML:1.0\n---\nimage_width: 1e20\nimage_height: 480\n").find("image_width"),
            std::string::npos);
  EXPECT_NE(
      error_of("%YAML:1.0\n---\nimage_width: 720\nimage_height: -3e19\n").find("image_height"),
      std::string::npos);
  EXPECT_NE(error_of("%YAML:1.0\n---\nimage_size: [ 1e20, 480 ]\n").find("image_size"),
            std::string::npos);
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << 720 << "image_height" << 480 << "camera_matrix" << k_of(p)
     << "distortion_coefficients" << cv::Mat(1, 3, CV_64F, cv::Scalar(0.1));
  EXPECT_NE(error_of(fs.releaseAndGetString()).find("distortion"), std::string::npos);
  EXPECT_NE(error_of(write_calibration(p, ".yaml", "model", "orthographic")).find("unknown lens"),
            std::string::npos);
  CameraParams bad = p;
  bad.fx_px = -1.0;
  EXPECT_FALSE(CameraModel::create(bad).has_value());
  EXPECT_EQ(validate(bad).error().field, "fx_px");
  CameraParams fish = fisheye_params();
  fish.distortion_count = 5;
  EXPECT_EQ(validate(fish).error().field, "distortion");
}

}  // namespace
}  // namespace fbpf::core::vision
