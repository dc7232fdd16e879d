#include "drivers/camera/camera.hpp"

namespace fbpf::drivers::camera {

const char* to_string(Field field) {
  switch (field) {
    case Field::kProgressive:
      return "progressive";
    case Field::kInterlaced:
      return "interlaced";
    case Field::kTop:
      return "top";
    case Field::kBottom:
      return "bottom";
  }
  return "?";
}

const char* to_string(PixelFormat format) {
  switch (format) {
    case PixelFormat::kYuyv:
      return "YUYV";
    case PixelFormat::kGrey:
      return "GREY";
    case PixelFormat::kMjpeg:
      return "MJPEG";
    case PixelFormat::kDecoded:
      return "decoded";
  }
  return "?";
}

const char* to_string(Status status) {
  switch (status) {
    case Status::kFrame:
      return "frame";
    case Status::kTimeout:
      return "timeout";
    case Status::kDeviceLost:
      return "device lost";
    case Status::kEndOfStream:
      return "end of stream";
    case Status::kPoolExhausted:
      return "pool exhausted";
    case Status::kError:
      return "error";
  }
  return "?";
}

Stats Camera::stats() const noexcept {
  const auto r = [](const std::atomic<std::uint64_t>& c) {
    return c.load(std::memory_order_relaxed);
  };
  const Counters& c = counters_;
  return Stats{.frames = r(c.frames),
               .drops = r(c.drops),
               .superseded = r(c.superseded),
               .error_frames = r(c.error_frames),
               .bad_frames = r(c.bad_frames),
               .timeouts = r(c.timeouts),
               .interrupted = r(c.interrupted),
               .pool_exhausted = r(c.pool_exhausted),
               .device_lost = r(c.device_lost),
               .reopened = r(c.reopened),
               .timestamp_errors = r(c.timestamp_errors)};
}

}  // namespace fbpf::drivers::camera
