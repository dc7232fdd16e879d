// What a V4L2 device offers, for `fbpf camera probe`: capabilities, inputs and standards, pixel
// formats with their frame sizes and rates, controls, and the buffers' timestamp clock and source.
// Thread context: thread-bound (tools).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/common/expected.hpp"

namespace fbpf::drivers::camera {

struct V4l2Probe {
  struct Size {
    int width_px = 0;
    int height_px = 0;
    std::vector<double> rates_hz;  // discrete intervals; a stepwise range gives min and max
  };
  struct PixelFormatInfo {
    std::string fourcc;  // "YUYV"
    std::string description;
    bool compressed = false;
    std::vector<Size> sizes;
  };
  struct Control {
    std::string name;
    std::int64_t minimum = 0, maximum = 0, step = 0, default_value = 0, value = 0;
  };
  struct Input {
    int index = 0;
    std::string name;
    bool analog = false;  // lists TV standards
    std::string standards;
  };
  std::string driver, card, bus_info;
  std::uint32_t capabilities = 0;
  std::vector<std::string> capability_names;
  std::vector<Input> inputs;
  int current_input = -1;
  std::string current_standard;
  std::vector<PixelFormatInfo> formats;
  std::vector<Control> controls;
  std::string current_format;    // G_FMT: "720x480 YUYV field interlaced bytesperline 1440 ..."
  std::string timestamp_clock;   // "monotonic", "copy", "unknown"
  std::string timestamp_source;  // "end of frame", "start of exposure"
};

[[nodiscard]] Expected<V4l2Probe> probe_v4l2(const std::string& device_path);

[[nodiscard]] std::string fourcc_text(std::uint32_t fourcc);

}  // namespace fbpf::drivers::camera
