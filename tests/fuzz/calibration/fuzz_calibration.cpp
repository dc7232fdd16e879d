// libFuzzer target: a camera calibration file (OpenCV's YAML or XML, the [vision] calibration
// key) through core::vision::parse_opencv_calibration. Any text gives parameters or an error
// naming what was wrong; parameters it accepts pass validate() and make a camera model whose
// projection of the optical axis is finite (issue 18: image_width 1e20 reached a float-to-int
// conversion; UBSan catches that class, ASan the rest).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/vision/camera_model.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using fbpf::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto params = fbpf::core::vision::parse_opencv_calibration(text, "fuzz.yaml");
  if (!params) {
    check(!params.error().message.empty());
    return 0;
  }
  check(fbpf::core::vision::validate(*params).has_value());
  const auto model = fbpf::core::vision::CameraModel::create(*params);
  check(model.has_value());
  const cv::Point2d centre = model->project({0.0, 0.0, 1.0});
  check(std::isfinite(centre.x) && std::isfinite(centre.y));
  return 0;
}
