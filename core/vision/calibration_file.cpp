#include "core/vision/calibration_file.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace fbpf::core::vision {

namespace {

constexpr const char* kFormats =
    "expected OpenCV's YAML/XML (%YAML:1.0 with camera_matrix), ROS camera_info YAML "
    "(camera_matrix.data, distortion_model) or a Kalibr camchain (cam0.intrinsics)";
constexpr int kMaxImageSide = 16384;

// The first characters that are not blank or a YAML comment line.
std::string_view first_content(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
      ++i;
    } else if (c == '#') {
      const std::size_t eol = text.find('\n', i);
      i = eol == std::string_view::npos ? text.size() : eol + 1;
    } else {
      break;
    }
  }
  return text.substr(i);
}

bool is_opencv_storage(std::string_view text) {
  const std::string_view head = first_content(text);
  return head.starts_with("%YAML") || head.starts_with("<?xml") ||
         head.starts_with("<opencv_storage");
}

// The numbers of a sequence node, each finite; `key` names it in errors.
Expected<std::vector<double>> numbers(const YAML::Node& node, const std::string& key) {
  if (!node || !node.IsSequence()) {
    return make_error(key + ": expected a list of numbers", key);
  }
  std::vector<double> out;
  out.reserve(node.size());
  for (const YAML::Node& item : node) {
    double v = 0.0;
    if (!item.IsScalar() || !YAML::convert<double>::decode(item, v) || !std::isfinite(v)) {
      return make_error(key + ": \"" + (item.IsScalar() ? item.Scalar() : std::string("?")) +
                            "\" is not a finite number",
                        key);
    }
    out.push_back(v);
  }
  return out;
}

// An image side in pixels, range-checked before it becomes an int.
Expected<int> image_side(const YAML::Node& node, const std::string& key) {
  double v = 0.0;
  if (!node || !node.IsScalar() || !YAML::convert<double>::decode(node, v)) {
    return make_error(key + ": expected a number of pixels", key);
  }
  if (!(v >= 1.0 && v <= kMaxImageSide) || v != std::floor(v)) {
    return make_error(key + ": " + node.Scalar() + " is not a whole number of pixels in [1, " +
                          std::to_string(kMaxImageSide) + "]",
                      key);
  }
  return static_cast<int>(v);
}

std::string text_of(const YAML::Node& node) {
  return node && node.IsScalar() ? node.Scalar() : std::string();
}

// The distortion model's coefficients into p; `model` as ROS or Kalibr names it.
Expected<void> set_distortion(CameraParams& p, const std::string& model,
                              const std::vector<double>& k, const std::string& key) {
  std::size_t want = 0;
  if (model == "plumb_bob" || model == "radtan") {
    p.lens = LensModel::kPinholeRadTan;
    // ROS writes 5 (k3 often 0), Kalibr 4; OpenCV reads either.
    if (k.size() != 4 && k.size() != 5) {
      return make_error(
          key + ": " + model + " takes 4 or 5 coefficients, got " + std::to_string(k.size()), key);
    }
    want = k.size();
  } else if (model == "rational_polynomial") {
    p.lens = LensModel::kPinholeRadTan;
    want = 8;
  } else if (model == "equidistant") {
    p.lens = LensModel::kFisheyeKannalaBrandt;
    want = 4;
  } else if (model == "none") {
    p.lens = LensModel::kPinholeRadTan;
    want = 0;
  } else {
    return make_error("distortion_model \"" + model +
                          "\" is not one fbpf reads (plumb_bob, radtan, rational_polynomial, "
                          "equidistant, none)",
                      "distortion_model");
  }
  if (k.size() != want) {
    return make_error(key + ": " + model + " takes " + std::to_string(want) +
                          " coefficients, got " + std::to_string(k.size()),
                      key);
  }
  p.distortion = {};
  for (std::size_t i = 0; i < k.size(); ++i) {
    p.distortion[i] = k[i];
  }
  p.distortion_count = static_cast<int>(k.size());
  return {};
}

Expected<CameraParams> from_ros(const YAML::Node& root) {
  CameraParams p;
  auto width = image_side(root["image_width"], "image_width");
  if (!width) return Unexpected(width.error());
  auto height = image_side(root["image_height"], "image_height");
  if (!height) return Unexpected(height.error());
  p.width_px = *width;
  p.height_px = *height;
  auto k = numbers(root["camera_matrix"]["data"], "camera_matrix.data");
  if (!k) return Unexpected(k.error());
  if (k->size() != 9) {
    return make_error(
        "camera_matrix.data: expected 9 numbers (3×3, row-major), got " + std::to_string(k->size()),
        "camera_matrix.data");
  }
  const std::vector<double>& m = *k;
  if (m[1] != 0.0 || m[3] != 0.0 || m[6] != 0.0 || m[7] != 0.0 || m[8] != 1.0) {
    return make_error("camera_matrix.data: expected [fx 0 cx; 0 fy cy; 0 0 1] (no skew)",
                      "camera_matrix.data");
  }
  p.fx_px = m[0];
  p.cx_px = m[2];
  p.fy_px = m[4];
  p.cy_px = m[5];
  const std::string model = text_of(root["distortion_model"]);
  auto d = numbers(root["distortion_coefficients"]["data"], "distortion_coefficients.data");
  if (!d) return Unexpected(d.error());
  if (auto ok = set_distortion(p, model, *d, "distortion_coefficients.data"); !ok) {
    return Unexpected(ok.error());
  }
  return p;
}

Expected<CameraParams> from_kalibr(const YAML::Node& cam, const std::string& name) {
  CameraParams p;
  const std::string model = text_of(cam["camera_model"]);
  if (model != "pinhole") {
    return make_error(name + ".camera_model: \"" + model +
                          "\" is not one fbpf reads (pinhole; omni, ds, eucm are not)",
                      name + ".camera_model");
  }
  auto intrinsics = numbers(cam["intrinsics"], name + ".intrinsics");
  if (!intrinsics) return Unexpected(intrinsics.error());
  if (intrinsics->size() != 4) {
    return make_error(name + ".intrinsics: expected [fu, fv, pu, pv]", name + ".intrinsics");
  }
  p.fx_px = (*intrinsics)[0];
  p.fy_px = (*intrinsics)[1];
  p.cx_px = (*intrinsics)[2];
  p.cy_px = (*intrinsics)[3];
  const YAML::Node resolution = cam["resolution"];
  if (!resolution || !resolution.IsSequence() || resolution.size() != 2) {
    return make_error(name + ".resolution: expected [width, height]", name + ".resolution");
  }
  auto width = image_side(resolution[0], name + ".resolution");
  if (!width) return Unexpected(width.error());
  auto height = image_side(resolution[1], name + ".resolution");
  if (!height) return Unexpected(height.error());
  p.width_px = *width;
  p.height_px = *height;
  const YAML::Node coeffs = cam["distortion_coeffs"];
  std::vector<double> k;
  if (coeffs) {
    auto d = numbers(coeffs, name + ".distortion_coeffs");
    if (!d) return Unexpected(d.error());
    k = std::move(*d);
  }
  const std::string distortion = text_of(cam["distortion_model"]);
  if (auto ok = set_distortion(p, distortion.empty() ? "none" : distortion, k,
                               name + ".distortion_coeffs");
      !ok) {
    return Unexpected(ok.error());
  }
  return p;
}

Expected<CalibrationFile> from_yaml(std::string_view text, std::string_view camera) {
  const YAML::Node root = YAML::Load(std::string(text));
  if (!root.IsMap()) {
    return make_error(std::string("not a YAML map: ") + kFormats);
  }
  if (root["camera_matrix"] && root["camera_matrix"].IsMap()) {
    auto p = from_ros(root);
    if (!p) return Unexpected(p.error());
    return CalibrationFile{*p, CalibrationFormat::kRos};
  }
  const std::string name = camera.empty() ? std::string("cam0") : std::string(camera);
  const YAML::Node cam = root[name];
  if (cam && cam.IsMap() && cam["intrinsics"]) {
    auto p = from_kalibr(cam, name);
    if (!p) return Unexpected(p.error());
    return CalibrationFile{*p, CalibrationFormat::kKalibr};
  }
  if (!camera.empty() || root["cam0"]) {
    return make_error("no camera \"" + name + "\" with intrinsics in this Kalibr camchain", name);
  }
  return make_error(std::string("not a calibration: ") + kFormats);
}

}  // namespace

const char* to_string(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kOpenCv:
      return "opencv";
    case CalibrationFormat::kRos:
      return "ros";
    case CalibrationFormat::kKalibr:
      return "kalibr";
  }
  return "?";
}

Expected<CalibrationFile> parse_calibration(std::string_view text, std::string_view source,
                                            std::string_view camera) {
  const std::string where(source);
  if (is_opencv_storage(text)) {
    auto params = parse_opencv_calibration(text, source);
    if (!params) return Unexpected(params.error());
    return CalibrationFile{*params, CalibrationFormat::kOpenCv};
  }
  try {
    auto file = from_yaml(text, camera);
    if (!file) {
      return make_error(where + ": " + file.error().message, file.error().field);
    }
    if (auto ok = validate(file->params); !ok) {
      return make_error(where + " (" + to_string(file->format) + "): " + ok.error().message,
                        ok.error().field);
    }
    return file;
  } catch (const YAML::Exception& e) {
    return make_error(where + ": not readable YAML (line " + std::to_string(e.mark.line + 1) +
                      ": " + e.msg + "); " + kFormats);
  }
}

}  // namespace fbpf::core::vision
