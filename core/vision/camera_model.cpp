#include "core/vision/camera_model.hpp"

#include <cctype>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>

#include "core/common/range_error.hpp"

namespace fbpf::core::vision {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxImageSidePx = 16384;
constexpr int kUndistortIterations = 30;
constexpr double kUndistortToleranceSq = 1e-24;  // normalized units, squared
constexpr double kJacobianStep = 1e-7;           // normalized units
constexpr double kHalfPi = 1.5707963267948966;

cv::Point2d radtan_distort(const CameraParams& p, cv::Point2d u) {
  const auto& k = p.distortion;
  const double r2 = u.x * u.x + u.y * u.y;
  const double r4 = r2 * r2;
  const double r6 = r4 * r2;
  const double radial =
      (1.0 + k[0] * r2 + k[1] * r4 + k[4] * r6) / (1.0 + k[5] * r2 + k[6] * r4 + k[7] * r6);
  const double xy = u.x * u.y;
  return {u.x * radial + 2.0 * k[2] * xy + k[3] * (r2 + 2.0 * u.x * u.x),
          u.y * radial + k[2] * (r2 + 2.0 * u.y * u.y) + 2.0 * k[3] * xy};
}

// θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸) and its derivative.
double kb_theta_d(const CameraParams& p, double theta, double* derivative) {
  const auto& k = p.distortion;
  const double t2 = theta * theta;
  const double t4 = t2 * t2;
  const double t6 = t4 * t2;
  const double t8 = t4 * t4;
  if (derivative) {
    *derivative = 1.0 + 3.0 * k[0] * t2 + 5.0 * k[1] * t4 + 7.0 * k[2] * t6 + 9.0 * k[3] * t8;
  }
  return theta * (1.0 + k[0] * t2 + k[1] * t4 + k[2] * t6 + k[3] * t8);
}

// Distorted normalized point of the ray at angle θ from the axis, in direction (cx, cy)/r.
cv::Point2d kb_from_angle(const CameraParams& p, double theta, double dir_x, double dir_y) {
  const double td = kb_theta_d(p, theta, nullptr);
  return {td * dir_x, td * dir_y};
}

// Solves θ_d(θ) = theta_d for θ in [0, π) by Newton's method; NaN when it does not converge.
double kb_solve_theta(const CameraParams& p, double theta_d) {
  double theta = theta_d;
  for (int i = 0; i < kUndistortIterations; ++i) {
    double derivative = 0.0;
    const double f = kb_theta_d(p, theta, &derivative) - theta_d;
    if (std::abs(f) < 1e-14) {
      return theta;
    }
    if (!(std::abs(derivative) > 1e-12)) {
      break;
    }
    theta -= f / derivative;
  }
  const double f = kb_theta_d(p, theta, nullptr) - theta_d;
  return std::abs(f) < 1e-9 ? theta : kNaN;
}

cv::Point2d radtan_undistort(const CameraParams& p, cv::Point2d d) {
  // Gauss-Newton on distort(u) = d, numerical Jacobian, started at u = d.
  cv::Point2d u = d;
  for (int i = 0; i < kUndistortIterations; ++i) {
    const cv::Point2d f = radtan_distort(p, u) - d;
    if (f.dot(f) < kUndistortToleranceSq) {
      return u;
    }
    const cv::Point2d fx = (radtan_distort(p, {u.x + kJacobianStep, u.y}) -
                            radtan_distort(p, {u.x - kJacobianStep, u.y})) *
                           (0.5 / kJacobianStep);
    const cv::Point2d fy = (radtan_distort(p, {u.x, u.y + kJacobianStep}) -
                            radtan_distort(p, {u.x, u.y - kJacobianStep})) *
                           (0.5 / kJacobianStep);
    const double det = fx.x * fy.y - fy.x * fx.y;
    if (!(std::abs(det) > 1e-15)) {
      return {kNaN, kNaN};
    }
    u.x -= (fy.y * f.x - fy.x * f.y) / det;
    u.y -= (-fx.y * f.x + fx.x * f.y) / det;
  }
  const cv::Point2d f = radtan_distort(p, u) - d;
  return f.dot(f) < 1e-18 ? u : cv::Point2d(kNaN, kNaN);
}

// A whole number within 0..kMaxImageSidePx, checked before the conversion (a double out of
// int's range, or NaN, must never reach static_cast<int>).
Expected<int> int_of(double value, const char* key) {
  if (!std::isfinite(value) || value != std::floor(value)) {
    return make_error(std::string(key) + ": expected an integer", key);
  }
  if (value < 0.0 || value > kMaxImageSidePx) {
    return make_error(std::string(key) + ": out of range 0.." + std::to_string(kMaxImageSidePx),
                      key);
  }
  return static_cast<int>(value);
}

Expected<int> read_int(const cv::FileNode& node, const char* key) {
  if (node.empty() || !(node.isInt() || node.isReal())) {
    return make_error(std::string(key) + ": expected a number", key);
  }
  return int_of(static_cast<double>(node), key);
}

std::string lower(std::string text) {
  for (char& c : text) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return text;
}

Expected<CameraParams> parse_storage(cv::FileStorage& fs) {
  CameraParams p;
  // Image size: image_width/image_height (OpenCV's samples), or image_size/resolution [w, h].
  const cv::FileNode width = fs["image_width"];
  const cv::FileNode height = fs["image_height"];
  if (!width.empty() || !height.empty()) {
    auto w = read_int(width, "image_width");
    if (!w) return Unexpected(w.error());
    auto h = read_int(height, "image_height");
    if (!h) return Unexpected(h.error());
    p.width_px = *w;
    p.height_px = *h;
  } else {
    const char* key = !fs["image_size"].empty() ? "image_size" : "resolution";
    const cv::FileNode size = fs[key];
    std::vector<double> wh;
    if (size.isSeq()) {
      size >> wh;
    } else if (size.isMap()) {
      cv::Mat m;
      size >> m;
      if (!m.empty()) m.reshape(1, 1).convertTo(wh, CV_64F);
    }
    if (wh.size() != 2) {
      return make_error("image size missing: give image_width and image_height", "image_width");
    }
    auto w = int_of(wh[0], key);
    if (!w) return Unexpected(w.error());
    auto h = int_of(wh[1], key);
    if (!h) return Unexpected(h.error());
    p.width_px = *w;
    p.height_px = *h;
  }

  cv::Mat k;
  fs["camera_matrix"] >> k;
  if (k.empty()) {
    return make_error("camera_matrix: missing or not a matrix", "camera_matrix");
  }
  if (k.total() != 9 || k.channels() != 1) {
    return make_error("camera_matrix: expected a 3x3 matrix", "camera_matrix");
  }
  k = k.reshape(1, 3);
  k.convertTo(k, CV_64F);
  p.fx_px = k.at<double>(0, 0);
  p.fy_px = k.at<double>(1, 1);
  p.cx_px = k.at<double>(0, 2);
  p.cy_px = k.at<double>(1, 2);
  if (k.at<double>(0, 1) != 0.0) {
    return make_error("camera_matrix: skew is not supported (K[0][1] must be 0)", "camera_matrix");
  }

  // Lens model.
  std::string model;
  for (const char* key : {"model", "distortion_model", "camera_model"}) {
    const cv::FileNode node = fs[key];
    if (!node.empty() && node.isString()) {
      model = lower(static_cast<std::string>(node));
      break;
    }
  }
  if (model.empty()) {
    const cv::FileNode fisheye = fs["fisheye_model"];
    if (!fisheye.empty() && (fisheye.isInt() || fisheye.isReal())) {
      model = static_cast<double>(fisheye) != 0.0 ? "fisheye" : "pinhole";
    }
  }
  if (model.empty() || model == "pinhole" || model == "radtan" || model == "plumb_bob" ||
      model == "radial-tangential") {
    p.lens = LensModel::kPinholeRadTan;
  } else if (model == "fisheye" || model == "equidistant" || model == "kannala_brandt" ||
             model == "kb4") {
    p.lens = LensModel::kFisheyeKannalaBrandt;
  } else {
    return make_error("model: unknown lens model \"" + model +
                          "\" (pinhole, radtan, plumb_bob, fisheye, equidistant, kannala_brandt)",
                      "model");
  }

  cv::Mat d;
  const char* dkey = !fs["distortion_coefficients"].empty() ? "distortion_coefficients" : "D";
  fs[dkey] >> d;
  if (!d.empty()) {
    if (d.channels() != 1 || (d.rows != 1 && d.cols != 1) ||
        d.total() > kMaxDistortionCoefficients) {
      return make_error("distortion_coefficients: expected a vector of 4, 5 or 8 numbers",
                        "distortion");
    }
    d.reshape(1, 1).convertTo(d, CV_64F);
    p.distortion_count = static_cast<int>(d.total());
    for (int i = 0; i < p.distortion_count; ++i) {
      p.distortion[static_cast<std::size_t>(i)] = d.at<double>(0, i);
    }
  }
  if (auto ok = validate(p); !ok) {
    return Unexpected(ok.error());
  }
  return p;
}

}  // namespace

Expected<void> validate(const CameraParams& p) {
  auto bad = [](const std::string& field, const std::string& why) {
    return make_error(field + ": " + why, field);
  };
  const Interval side{.min = 1.0, .max = static_cast<double>(kMaxImageSidePx)};
  const Interval positive{.min = 0.0, .min_open = true};
  for (auto ok :
       {check_range("width_px", p.width_px, side), check_range("height_px", p.height_px, side),
        check_range("fx_px", p.fx_px, positive), check_range("fy_px", p.fy_px, positive)}) {
    if (!ok) return ok;
  }
  if (!std::isfinite(p.cx_px)) return bad("cx_px", "must be finite");
  if (!std::isfinite(p.cy_px)) return bad("cy_px", "must be finite");
  const int n = p.distortion_count;
  if (p.lens == LensModel::kPinholeRadTan) {
    if (n != 0 && n != 4 && n != 5 && n != 8) {
      return bad("distortion",
                 "the pinhole model takes 4, 5 or 8 coefficients, got " + std::to_string(n));
    }
  } else if (n != 0 && n != 4) {
    return bad("distortion", "the fisheye model takes 4 coefficients, got " + std::to_string(n));
  }
  for (std::size_t i = 0; i < kMaxDistortionCoefficients; ++i) {
    if (!std::isfinite(p.distortion[i])) return bad("distortion", "must be finite");
    if (static_cast<int>(i) >= n && p.distortion[i] != 0.0) {
      return bad("distortion", "coefficients beyond distortion_count must be 0");
    }
  }
  return {};
}

Expected<CameraParams> parse_opencv_calibration(std::string_view text, std::string_view source) {
  const std::string where(source);
  try {
    cv::FileStorage fs(std::string(text), cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) {
      return make_error(where + ": not an OpenCV YAML or XML file");
    }
    auto params = parse_storage(fs);
    if (!params) {
      return make_error(where + ": " + params.error().message, params.error().field);
    }
    return params;
  } catch (const cv::Exception& e) {
    return make_error(where + ": cannot parse: " + e.msg);
  } catch (const std::exception& e) {
    // OpenCV's parser also lets std::length_error and std::bad_alloc out (fuzz_calibration).
    return make_error(where + ": cannot parse: " + e.what());
  }
}

Expected<CameraModel> CameraModel::create(const CameraParams& params) {
  if (auto ok = validate(params); !ok) {
    return Unexpected(ok.error());
  }
  return CameraModel(params);
}

CameraModel CameraModel::ideal(int width_px, int height_px) {
  CameraParams p;
  p.width_px = width_px;
  p.height_px = height_px;
  p.fx_px = p.fy_px = static_cast<double>(width_px);
  p.cx_px = width_px / 2.0;
  p.cy_px = height_px / 2.0;
  return CameraModel(p);
}

cv::Point2d CameraModel::distort_normalized(cv::Point2d u) const {
  if (params_.lens == LensModel::kPinholeRadTan) {
    return radtan_distort(params_, u);
  }
  const double r = std::hypot(u.x, u.y);
  if (r < 1e-15) {
    return u;
  }
  return kb_from_angle(params_, std::atan(r), u.x / r, u.y / r);
}

cv::Point2d CameraModel::undistort_normalized(cv::Point2d d) const {
  if (params_.lens == LensModel::kPinholeRadTan) {
    return radtan_undistort(params_, d);
  }
  const double theta_d = std::hypot(d.x, d.y);
  if (theta_d < 1e-15) {
    return d;
  }
  const double theta = kb_solve_theta(params_, theta_d);
  if (!(theta >= 0.0 && theta < kHalfPi)) {
    return {kNaN, kNaN};
  }
  const double scale = std::tan(theta) / theta_d;
  return {d.x * scale, d.y * scale};
}

cv::Point2d CameraModel::project(const cv::Point3d& p) const {
  cv::Point2d d;
  if (params_.lens == LensModel::kPinholeRadTan) {
    if (!(p.z > 0.0)) {
      return {kNaN, kNaN};
    }
    d = radtan_distort(params_, {p.x / p.z, p.y / p.z});
  } else {
    const double rho = std::hypot(p.x, p.y);
    if (rho < 1e-15) {
      if (!(p.z > 0.0)) return {kNaN, kNaN};
      d = {0.0, 0.0};
    } else {
      d = kb_from_angle(params_, std::atan2(rho, p.z), p.x / rho, p.y / rho);
    }
  }
  return {params_.fx_px * d.x + params_.cx_px, params_.fy_px * d.y + params_.cy_px};
}

cv::Point3d CameraModel::unproject(cv::Point2d raw_px) const {
  const cv::Point2d d((raw_px.x - params_.cx_px) / params_.fx_px,
                      (raw_px.y - params_.cy_px) / params_.fy_px);
  if (params_.lens == LensModel::kPinholeRadTan) {
    const cv::Point2d u = radtan_undistort(params_, d);
    const double n = std::sqrt(u.x * u.x + u.y * u.y + 1.0);
    return {u.x / n, u.y / n, 1.0 / n};
  }
  const double theta_d = std::hypot(d.x, d.y);
  if (theta_d < 1e-15) {
    return {0.0, 0.0, 1.0};
  }
  const double theta = kb_solve_theta(params_, theta_d);
  const double s = std::sin(theta) / theta_d;
  return {d.x * s, d.y * s, std::cos(theta)};
}

cv::Point2d CameraModel::undistort_px(cv::Point2d raw_px) const {
  const cv::Point2d u = undistort_normalized(
      {(raw_px.x - params_.cx_px) / params_.fx_px, (raw_px.y - params_.cy_px) / params_.fy_px});
  return {params_.fx_px * u.x + params_.cx_px, params_.fy_px * u.y + params_.cy_px};
}

cv::Point2d CameraModel::distort_px(cv::Point2d undistorted_px) const {
  const cv::Point2d d = distort_normalized({(undistorted_px.x - params_.cx_px) / params_.fx_px,
                                            (undistorted_px.y - params_.cy_px) / params_.fy_px});
  return {params_.fx_px * d.x + params_.cx_px, params_.fy_px * d.y + params_.cy_px};
}

void CameraModel::undistort_px(std::span<const cv::Point2f> raw_px,
                               std::span<cv::Point2f> out) const {
  const bool plain = params_.distortion_count == 0;
  for (std::size_t i = 0; i < raw_px.size() && i < out.size(); ++i) {
    if (plain) {
      out[i] = raw_px[i];
      continue;
    }
    const cv::Point2d u = undistort_px(
        cv::Point2d(static_cast<double>(raw_px[i].x), static_cast<double>(raw_px[i].y)));
    out[i] = cv::Point2f(static_cast<float>(u.x), static_cast<float>(u.y));
  }
}

CameraModel CameraModel::field(Field field) const {
  if (!is_one_field(field)) {
    return *this;
  }
  CameraParams p = params_;
  const double offset = field == Field::kBottom ? 1.0 : 0.0;
  p.height_px = params_.height_px / 2;
  p.fy_px = params_.fy_px / 2.0;
  p.cy_px = (params_.cy_px - offset) / 2.0;
  return CameraModel(p);
}

double CameraModel::field_to_frame_v(double v_field_px, Field field) {
  switch (field) {
    case Field::kTop:
      return 2.0 * v_field_px;
    case Field::kBottom:
      return 2.0 * v_field_px + 1.0;
    default:
      return v_field_px;
  }
}

double CameraModel::frame_to_field_v(double v_frame_px, Field field) {
  switch (field) {
    case Field::kTop:
      return v_frame_px / 2.0;
    case Field::kBottom:
      return (v_frame_px - 1.0) / 2.0;
    default:
      return v_frame_px;
  }
}

}  // namespace fbpf::core::vision
