#include "drivers/camera/camera.hpp"

#include <array>
#include <cstdio>
#include <cstring>

#include "core/common/enum_names.hpp"

namespace fbpf::drivers::camera {

const char* to_string(PixelFormat format) {
  constexpr std::array<const char*, 4> kNames = {"YUYV", "GREY", "MJPEG", "decoded"};
  return enum_name(kNames, format);
}

const char* to_string(Status status) {
  constexpr std::array<const char*, 6> kNames = {"frame",         "timeout",        "device lost",
                                                 "end of stream", "pool exhausted", "error"};
  return enum_name(kNames, status);
}

namespace {
constexpr std::uint32_t fourcc(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(a)) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b)) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(c)) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(d)) << 24;
}
constexpr std::uint32_t kGrey = fourcc('G', 'R', 'E', 'Y');
constexpr std::uint32_t kGreyInterlaced = fourcc('G', 'R', 'Y', 'I');
constexpr std::uint32_t kGreyTop = fourcc('G', 'R', 'Y', 'T');
constexpr std::uint32_t kGreyBottom = fourcc('G', 'R', 'Y', 'B');
}  // namespace

std::uint32_t luma_fourcc(Field field) noexcept {
  switch (field) {
    case Field::kProgressive:
      return kGrey;
    case Field::kInterlaced:
      return kGreyInterlaced;
    case Field::kTop:
      return kGreyTop;
    case Field::kBottom:
      return kGreyBottom;
    case Field::kAlternate:  // a request, never a frame's
      break;
  }
  return kGrey;
}

FrameView from_meta(const core::rt::FrameMeta& m, const std::uint8_t* luma,
                    std::uint32_t slot) noexcept {
  const Field field = m.fourcc == kGreyInterlaced ? Field::kInterlaced
                      : m.fourcc == kGreyTop      ? Field::kTop
                      : m.fourcc == kGreyBottom   ? Field::kBottom
                                                  : Field::kProgressive;
  return FrameView{.luma = luma,
                   .width_px = m.width_px,
                   .height_px = m.height_px,
                   .stride_bytes = m.stride_bytes,
                   .t_ns = m.stamp_ns,
                   .received_t_ns = m.received_ns,
                   .sequence = m.sequence,
                   .field = field,
                   .slot = slot};
}

void Camera::publish(const FrameView& f) noexcept {
  pool_.publish(f.slot, core::rt::FrameMeta{.stamp_ns = f.t_ns,
                                            .received_ns = f.received_t_ns,
                                            .sequence = f.sequence,
                                            .width_px = f.width_px,
                                            .height_px = f.height_px,
                                            .stride_bytes = f.stride_bytes,
                                            .fourcc = luma_fourcc(f.field),
                                            .size_bytes = static_cast<std::size_t>(f.stride_bytes) *
                                                          static_cast<std::size_t>(f.height_px)});
}

Status Camera::refuse_before_start(const char* scheme, const char* path) noexcept {
  std::snprintf(error_, sizeof error_, "%s%s: next() before start()", scheme, path);
  return Status::kError;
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

platform::DeviceStatus device_status(const Camera& camera, Status last, std::string_view uri,
                                     std::int64_t t_ns) noexcept {
  using platform::DeviceState;
  platform::DeviceStatus out;
  out.kind = platform::DeviceKind::kCamera;
  out.set_uri(uri);
  out.t_ns = t_ns;
  switch (last) {
    case Status::kFrame:
    case Status::kPoolExhausted:
      out.state = DeviceState::kStreaming;
      break;
    case Status::kTimeout:
    case Status::kDeviceLost:
      out.state = DeviceState::kLost;
      break;
    case Status::kEndOfStream:
    case Status::kError:
      out.state = DeviceState::kFailed;
      break;
  }
  if (last != Status::kFrame) {
    // Another thread than the camera's reads the published copy, never the buffer being written.
    std::array<char, 256> published{};
    const char* detail = camera.published_error(published) ? published.data() : camera.last_error();
    out.set_error(static_cast<int>(last),
                  detail != nullptr && *detail != '\0' ? detail : to_string(last));
  }
  const Stats s = camera.stats();
  if (out.state == DeviceState::kStreaming && s.frames == 0) {
    out.state = DeviceState::kOpen;  // started, nothing yet
  }
  out.counters.items = s.frames;
  out.counters.errors = s.error_frames + s.bad_frames + s.timestamp_errors;
  out.counters.drops = s.drops + s.pool_exhausted;
  out.counters.timeouts = s.timeouts;
  out.counters.reopens = s.reopened;
  return out;
}

void Camera::publish_error() noexcept {
  std::array<char, 256> copy{};
  std::memcpy(copy.data(), error_, sizeof error_);
  copy.back() = '\0';
  published_error_.publish(copy);
}

bool Camera::published_error(std::array<char, 256>& out) const noexcept {
  return published_error_.read(out) != 0;
}

}  // namespace fbpf::drivers::camera
