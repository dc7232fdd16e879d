#include "daemon/common/camera_calibration.hpp"

#include <string>

#include "core/vision/calibration_file.hpp"
#include "drivers/platform/read_file.hpp"

namespace fbpf::config {

Expected<core::vision::CameraModel> load_camera_model(const std::filesystem::path& path) {
  auto text = drivers::platform::read_file(path, kMaxTextFileBytes);
  if (!text) {
    return Unexpected(text.error());
  }
  if (path.extension() == ".toml") {
    auto config = parse_config(*text, path.string());
    if (!config) return Unexpected(config.error());
    if (!config->vision.camera) {
      return make_error(path.string() + ": no [camera_model] table");
    }
    return core::vision::CameraModel::create(*config->vision.camera);
  }
  auto file = core::vision::parse_calibration(*text, path.string());
  if (!file) return Unexpected(file.error());
  return core::vision::CameraModel::create(file->params);
}

Expected<core::vision::CameraModel> camera_model_from(const VisionConfig& vision, int width_px,
                                                      int height_px) {
  if (!vision.calibration_file.empty()) {
    return load_camera_model(vision.calibration_file);
  }
  if (vision.camera) {
    return core::vision::CameraModel::create(*vision.camera);
  }
  return core::vision::CameraModel::ideal(width_px, height_px);
}

}  // namespace fbpf::config
