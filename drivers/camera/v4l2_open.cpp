// The V4L2 camera's open steps (docs/realtime.md §8), in the order open_device() runs them:
// open and QUERYCAP, input and TV standard, the pixel format, S_FMT and the driver's answer, the
// frame rate, REQBUFS/QUERYBUF/mmap, QBUF and STREAMON; and close_device(), their undoing. Each
// failure names its step (V4l2Camera::kStep*). start() and the reopen after a lost device run
// them; the streaming side is in v4l2_camera.cpp.
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <optional>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "drivers/camera/v4l2_camera.hpp"

namespace fbpf::drivers::camera {

namespace {

using core::kNsPerS;
// NTSC field period 1001/60000 s; PAL 1/50 s.
constexpr std::int64_t kNtscFieldNs = 16'683'333;
constexpr std::int64_t kPalFieldNs = 20'000'000;

}  // namespace

Expected<void> V4l2Camera::step_failed(const char* step) noexcept {
  close_device();
  return make_error(error_, step);
}

Expected<void> V4l2Camera::ioctl_failed(const char* step, const char* request) noexcept {
  set_error("%s: %s: %s", path_.c_str(), request, std::strerror(errno));
  return step_failed(step);
}

Expected<void> V4l2Camera::open_device() noexcept {
  v4l2_capability cap{};
  std::uint64_t standard = 0;
  std::uint32_t want_fourcc = 0;
  int width = 0;
  int height = 0;
  if (auto ok = open_and_query(cap); !ok) return ok;
  if (auto ok = select_input(standard); !ok) return ok;
  if (auto ok = choose_pixel_format(want_fourcc); !ok) return ok;
  if (auto ok = set_format(want_fourcc, width, height); !ok) return ok;
  const double rate_hz = frame_rate(standard, height);
  if (auto ok = settle_format(cap, width, height, rate_hz); !ok) return ok;
  if (auto ok = map_buffers(); !ok) return ok;
  return stream_on();
}

Expected<void> V4l2Camera::open_and_query(v4l2_capability& cap) noexcept {
  do {
    fd_ = ::open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  } while (fd_ < 0 && errno == EINTR);
  if (fd_ < 0) {
    set_error("%s: open: %s", path_.c_str(), std::strerror(errno));
    return make_error(error_, kStepOpen);
  }
  struct stat st {};
  poll_reliable_ = ::fstat(fd_, &st) == 0 && S_ISCHR(st.st_mode);
  if (xioctl(VIDIOC_QUERYCAP, &cap) < 0) {
    return ioctl_failed(kStepOpen, "VIDIOC_QUERYCAP (not a V4L2 device?)");
  }
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
    set_error("%s: VIDIOC_QUERYCAP: %s is not a streaming video capture device (caps 0x%08x)",
              path_.c_str(), reinterpret_cast<const char*>(cap.card), caps);
    return step_failed(kStepOpen);
  }
  return {};
}

Expected<void> V4l2Camera::select_input(std::uint64_t& standard) noexcept {
  if (options_.input >= 0) {
    int index = options_.input;
    if (xioctl(VIDIOC_S_INPUT, &index) < 0) return ioctl_failed(kStepInput, "VIDIOC_S_INPUT");
  }
  // Only analog inputs list standards; the others are left alone.
  int current = 0;
  v4l2_input input{};
  if (xioctl(VIDIOC_G_INPUT, &current) == 0) {
    input.index = static_cast<std::uint32_t>(current);
    if (xioctl(VIDIOC_ENUMINPUT, &input) == 0 && input.std != 0 &&
        options_.standard != VideoStandard::kNone) {
      v4l2_std_id want = options_.standard == VideoStandard::kNtsc ? V4L2_STD_NTSC_M : V4L2_STD_PAL;
      if ((input.std & want) == 0) {
        set_error("%s: VIDIOC_ENUMINPUT: input %d does not support %s", path_.c_str(), current,
                  to_string(options_.standard));
        return step_failed(kStepInput);
      }
      if (xioctl(VIDIOC_S_STD, &want) < 0) return ioctl_failed(kStepInput, "VIDIOC_S_STD");
    }
  }
  v4l2_std_id current_standard = 0;
  standard = xioctl(VIDIOC_G_STD, &current_standard) == 0 ? current_standard : 0;  // 0: digital
  return {};
}

Expected<void> V4l2Camera::choose_pixel_format(std::uint32_t& want_fourcc) noexcept {
  // What the card lists, in the order of preference.
  bool has_yuyv = false, has_grey = false, has_mjpeg = false;
  for (std::uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(VIDIOC_ENUM_FMT, &d) < 0) break;
    has_yuyv = has_yuyv || d.pixelformat == V4L2_PIX_FMT_YUYV;
    has_grey = has_grey || d.pixelformat == V4L2_PIX_FMT_GREY;
    has_mjpeg =
        has_mjpeg || d.pixelformat == V4L2_PIX_FMT_MJPEG || d.pixelformat == V4L2_PIX_FMT_JPEG;
  }
  switch (options_.format) {
    case FormatChoice::kAuto:
      want_fourcc = has_grey    ? V4L2_PIX_FMT_GREY
                    : has_yuyv  ? V4L2_PIX_FMT_YUYV
                    : has_mjpeg ? V4L2_PIX_FMT_MJPEG
                                : 0;
      break;
    case FormatChoice::kYuyv:
      want_fourcc = has_yuyv ? V4L2_PIX_FMT_YUYV : 0;
      break;
    case FormatChoice::kGrey:
      want_fourcc = has_grey ? V4L2_PIX_FMT_GREY : 0;
      break;
    case FormatChoice::kMjpeg:
      want_fourcc = has_mjpeg ? V4L2_PIX_FMT_MJPEG : 0;
      break;
  }
  if (want_fourcc == 0) {
    set_error("%s: VIDIOC_ENUM_FMT: no usable pixel format for format=%s (card lists%s%s%s)",
              path_.c_str(), to_string(options_.format), has_yuyv ? " YUYV" : "",
              has_grey ? " GREY" : "", has_mjpeg ? " MJPEG" : " nothing fbpf reads");
    return step_failed(kStepPixelFormat);
  }
  return {};
}

std::optional<V4l2Camera::Layout> V4l2Camera::layout_of(std::uint32_t v4l2_field) noexcept {
  switch (v4l2_field) {
    case V4L2_FIELD_NONE:
    case V4L2_FIELD_ANY:  // drivers should not return it; treat as progressive
      return Layout::kProgressive;
    case V4L2_FIELD_INTERLACED:
    case V4L2_FIELD_INTERLACED_TB:
    case V4L2_FIELD_INTERLACED_BT:
      return Layout::kWoven;
    case V4L2_FIELD_SEQ_TB:  // one field after the other in the buffer, in time order
    case V4L2_FIELD_SEQ_BT:
      return v4l2_field == V4L2_FIELD_SEQ_TB ? Layout::kSequentialTb : Layout::kSequentialBt;
    case V4L2_FIELD_TOP:
    case V4L2_FIELD_BOTTOM:
    case V4L2_FIELD_ALTERNATE:
      return Layout::kOneField;
    default:
      return std::nullopt;
  }
}

Expected<void> V4l2Camera::set_format(std::uint32_t want_fourcc, int& width, int& height) noexcept {
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<std::uint32_t>(options_.width_px);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(options_.height_px);
  fmt.fmt.pix.pixelformat = want_fourcc;
  fmt.fmt.pix.field =
      options_.field == Field::kAlternate ? V4L2_FIELD_ALTERNATE : V4L2_FIELD_INTERLACED;
  if (xioctl(VIDIOC_S_FMT, &fmt) < 0) {
    // MJPEG is also known as JPEG on some drivers.
    if (want_fourcc != V4L2_PIX_FMT_MJPEG) return ioctl_failed(kStepFormat, "VIDIOC_S_FMT");
    fmt.fmt.pix.pixelformat = V4L2_PIX_FMT_JPEG;
    if (xioctl(VIDIOC_S_FMT, &fmt) < 0) return ioctl_failed(kStepFormat, "VIDIOC_S_FMT");
  }
  // Use what the driver returns.
  const v4l2_pix_format& pix = fmt.fmt.pix;
  fourcc_ = pix.pixelformat;
  const bool compressed = fourcc_ == V4L2_PIX_FMT_MJPEG || fourcc_ == V4L2_PIX_FMT_JPEG;
  if (fourcc_ != want_fourcc && !(compressed && want_fourcc == V4L2_PIX_FMT_MJPEG)) {
    set_error("%s: VIDIOC_S_FMT: the driver changed the pixel format to 0x%08x", path_.c_str(),
              fourcc_);
    return step_failed(kStepFormat);
  }
  width = static_cast<int>(pix.width);
  height = static_cast<int>(pix.height);
  const int bpp = fourcc_ == V4L2_PIX_FMT_YUYV ? 2 : 1;
  bytesperline_ = compressed ? width : static_cast<int>(pix.bytesperline);
  if (!compressed && bytesperline_ == 0) bytesperline_ = width * bpp;
  sizeimage_ = pix.sizeimage;
  v4l2_field_ = pix.field;
  if (width < 16 || height < 2 || width > 8192 || height > 8192 ||
      (!compressed &&
       (bytesperline_ < width * bpp ||
        sizeimage_ < static_cast<std::uint64_t>(bytesperline_) * static_cast<unsigned>(height)))) {
    set_error("%s: VIDIOC_S_FMT: driver format unusable: %dx%d bytesperline %d sizeimage %u",
              path_.c_str(), width, height, bytesperline_, sizeimage_);
    return step_failed(kStepFormat);
  }
  const std::optional<Layout> layout = layout_of(v4l2_field_);
  if (!layout) {
    set_error("%s: VIDIOC_S_FMT: the driver returned unknown field order %u", path_.c_str(),
              v4l2_field_);
    return step_failed(kStepFormat);
  }
  layout_ = *layout;
  if (options_.field != Field::kProgressive && layout_ == Layout::kProgressive) {
    set_error(
        "%s: VIDIOC_S_FMT: field=%s needs interlaced video; the driver delivers progressive "
        "frames",
        path_.c_str(), to_string(options_.field));
    return step_failed(kStepFormat);
  }
  if (layout_ == Layout::kOneField &&
      ((options_.field == Field::kTop && v4l2_field_ == V4L2_FIELD_BOTTOM) ||
       (options_.field == Field::kBottom && v4l2_field_ == V4L2_FIELD_TOP))) {
    set_error("%s: VIDIOC_S_FMT: field=%s but the driver delivers %s fields only", path_.c_str(),
              to_string(options_.field), v4l2_field_ == V4L2_FIELD_TOP ? "top" : "bottom");
    return step_failed(kStepFormat);
  }
  return {};
}

double V4l2Camera::frame_rate(std::uint64_t standard, int height) noexcept {
  // Field order and period: from the field code, else from the standard (NTSC sends the bottom
  // field first, the others the top one), else from the frame height.
  const bool is_525 =
      standard != 0 ? (standard & V4L2_STD_525_60) != 0 : height == 480 || height == 240;
  if (v4l2_field_ == V4L2_FIELD_INTERLACED_TB || v4l2_field_ == V4L2_FIELD_SEQ_TB) {
    first_field_ = Field::kTop;
  } else if (v4l2_field_ == V4L2_FIELD_INTERLACED_BT || v4l2_field_ == V4L2_FIELD_SEQ_BT) {
    first_field_ = Field::kBottom;
  } else {
    first_field_ = is_525 ? Field::kBottom : Field::kTop;
  }
  field_period_ns_ = is_525 ? kNtscFieldNs : kPalFieldNs;
  // The driver's frame interval where it reports one (G_PARM), else the standard's.
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator != 0 &&
      parm.parm.capture.timeperframe.denominator != 0) {
    const auto& tpf = parm.parm.capture.timeperframe;
    if (layout_ != Layout::kProgressive && v4l2_field_ != V4L2_FIELD_ALTERNATE) {
      field_period_ns_ = static_cast<std::int64_t>(tpf.numerator) * kNsPerS / tpf.denominator / 2;
    }
    return static_cast<double>(tpf.denominator) / tpf.numerator;
  }
  if (layout_ != Layout::kProgressive) {
    return static_cast<double>(kNsPerS) / static_cast<double>(2 * field_period_ns_);
  }
  return 0.0;
}

Expected<void> V4l2Camera::settle_format(const v4l2_capability& cap, int width, int height,
                                         double rate_hz) noexcept {
  const bool split = options_.field != Field::kProgressive && layout_ != Layout::kOneField;
  Format f;
  f.width_px = width;
  f.height_px = split ? height / 2 : height;
  f.stride_bytes = width;
  f.source_format = fourcc_ == V4L2_PIX_FMT_YUYV   ? PixelFormat::kYuyv
                    : fourcc_ == V4L2_PIX_FMT_GREY ? PixelFormat::kGrey
                                                   : PixelFormat::kMjpeg;
  f.source_width_px = width;
  f.source_height_px = height;
  f.source_stride_bytes = bytesperline_;
  f.source_size_bytes = sizeimage_;
  f.source_field = layout_ == Layout::kProgressive    ? Field::kProgressive
                   : v4l2_field_ == V4L2_FIELD_TOP    ? Field::kTop
                   : v4l2_field_ == V4L2_FIELD_BOTTOM ? Field::kBottom
                                                      : Field::kInterlaced;
  f.rate_hz =
      options_.field == Field::kAlternate && layout_ != Layout::kOneField ? 2.0 * rate_hz : rate_hz;
  if (started_) {
    // A reopen: the frame pool is sized for the first format.
    if (f.width_px != format_.width_px || f.height_px != format_.height_px) {
      set_error("%s: VIDIOC_S_FMT: came back with a different format (%dx%d, was %dx%d)",
                path_.c_str(), f.width_px, f.height_px, format_.width_px, format_.height_px);
      return step_failed(kStepFormat);
    }
    return {};
  }
  f.description = std::string(reinterpret_cast<const char*>(cap.driver)) + " \"" +
                  reinterpret_cast<const char*>(cap.card) + "\" at " + path_;
  format_ = std::move(f);
  return {};
}

Expected<void> V4l2Camera::map_buffers() noexcept {
  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(options_.buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(VIDIOC_REQBUFS, &req) < 0) return ioctl_failed(kStepBuffers, "VIDIOC_REQBUFS");
  if (req.count < 2 || req.count > kMaxBuffers) {
    set_error("%s: VIDIOC_REQBUFS: the driver granted %u buffers (need 2..%zu)", path_.c_str(),
              req.count, kMaxBuffers);
    return step_failed(kStepBuffers);
  }
  buffer_count_ = req.count;
  const bool compressed = fourcc_ == V4L2_PIX_FMT_MJPEG || fourcc_ == V4L2_PIX_FMT_JPEG;
  for (std::uint32_t i = 0; i < buffer_count_; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(VIDIOC_QUERYBUF, &b) < 0) return ioctl_failed(kStepBuffers, "VIDIOC_QUERYBUF");
    if (!compressed && b.length < sizeimage_) {
      set_error("%s: VIDIOC_QUERYBUF: buffer %u is %u bytes, smaller than sizeimage %u",
                path_.c_str(), i, b.length, sizeimage_);
      return step_failed(kStepBuffers);
    }
    if (i == 0) {
      const std::uint32_t src = b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK;
      stamp_start_of_exposure_ = src == V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
      timestamp_source_ = stamp_start_of_exposure_ ? "start of exposure" : "end of frame";
    }
    void* p = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (p == MAP_FAILED) return ioctl_failed(kStepBuffers, "mmap");
    buffers_[i] = Mapping{p, b.length};
  }
  return {};
}

Expected<void> V4l2Camera::stream_on() noexcept {
  for (std::uint32_t i = 0; i < buffer_count_; ++i) {
    if (!queue(i)) return step_failed(kStepStream);
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(VIDIOC_STREAMON, &type) < 0) return ioctl_failed(kStepStream, "VIDIOC_STREAMON");
  streaming_ = true;
  have_last_ = false;
  return {};
}

void V4l2Camera::close_device() noexcept {
  if (fd_ < 0) return;
  if (streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    (void)xioctl(VIDIOC_STREAMOFF, &type);
    streaming_ = false;
  }
  bool mapped = false;
  for (std::uint32_t i = 0; i < kMaxBuffers; ++i) {
    if (buffers_[i].data != nullptr) {
      ::munmap(buffers_[i].data, buffers_[i].length);
      buffers_[i] = Mapping{};
      mapped = true;
    }
  }
  if (mapped) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    (void)xioctl(VIDIOC_REQBUFS, &req);  // count 0 frees them; fails harmlessly when gone
  }
  buffer_count_ = 0;
  ::close(fd_);
  fd_ = -1;
}

}  // namespace fbpf::drivers::camera
