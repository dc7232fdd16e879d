#include "drivers/camera/v4l2_camera.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <optional>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "drivers/camera/luma_convert.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::camera {

namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;
// NTSC field period 1001/60000 s; PAL 1/50 s.
constexpr std::int64_t kNtscFieldNs = 16'683'333;
constexpr std::int64_t kPalFieldNs = 20'000'000;
// A sequence jump larger than this is a restart of the device's counter, not a drop.
constexpr std::uint64_t kMaxPlausibleGap = 1'000'000;

bool is_loss(int err) {
  return err == ENODEV || err == ENXIO || err == EBADF;
}

Field field_of_buffer(std::uint32_t v4l2_field) {
  return v4l2_field == V4L2_FIELD_BOTTOM ? Field::kBottom : Field::kTop;
}

}  // namespace

struct V4l2Camera::MjpegDecoder {
  cv::Mat grey;  // the last decoded frame (cv::imdecode allocates it)
};

V4l2Camera::V4l2Camera(std::string device_path, const Options& options)
    : path_(std::move(device_path)), options_(options) {}

V4l2Camera::~V4l2Camera() {
  stop();
}

void V4l2Camera::set_error(const char* format, ...) noexcept {
  va_list args;
  va_start(args, format);
  std::vsnprintf(error_, sizeof error_, format, args);
  va_end(args);
}

int V4l2Camera::xioctl(unsigned long request, void* arg) noexcept {
  for (;;) {
    const int r = ::ioctl(fd_, request, arg);
    if (r >= 0 || errno != EINTR) {
      return r;
    }
    bump(counters_.interrupted);
  }
}

bool V4l2Camera::queue(std::uint32_t index) noexcept {
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  if (xioctl(VIDIOC_QBUF, &b) < 0) {
    if (is_loss(errno)) {
      lose_device();
    } else {
      set_error("%s: VIDIOC_QBUF: %s", path_.c_str(), std::strerror(errno));
    }
    return false;
  }
  return true;
}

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

Expected<void> V4l2Camera::start() {
  if (started_) return {};
  if (auto ok = open_device(); !ok) return ok;
  const bool two_slots = options_.field == Field::kAlternate;
  pool_.reset(
      static_cast<std::uint32_t>(options_.pool_slots + (two_slots ? 1 : 0)),
      static_cast<std::size_t>(format_.stride_bytes) * static_cast<std::size_t>(format_.height_px));
  if (format_.source_format == PixelFormat::kMjpeg) {
    mjpeg_ = std::make_unique<MjpegDecoder>();
  }
  started_ = true;
  backoff_.configure(options_.reopen_min_ms, options_.reopen_max_ms);
  return {};
}

void V4l2Camera::stop() noexcept {
  if (has_pending_) {
    pool_.release(pending_.slot);
    has_pending_ = false;
  }
  close_device();
  lost_ = false;
}

void V4l2Camera::lose_device() noexcept {
  if (lost_) return;
  lost_ = true;
  bump(counters_.device_lost);
  set_error("%s: device lost (%s); reopening with back-off", path_.c_str(), std::strerror(errno));
  streaming_ = false;  // STREAMOFF would fail on a vanished device anyway
  close_device();
  if (has_pending_) {
    pool_.release(pending_.slot);
    has_pending_ = false;
  }
  backoff_.lost(platform::now_ns());
}

bool V4l2Camera::try_reopen() noexcept {
  if (!backoff_.due(platform::now_ns())) return false;
  char saved[sizeof error_];
  std::memcpy(saved, error_, sizeof saved);
  if (!open_device()) {
    // Keep the loss message, with the latest reason appended.
    char reason[sizeof error_];
    std::memcpy(reason, error_, sizeof reason);
    std::snprintf(error_, sizeof error_, "%.110s; last attempt: %.110s", saved, reason);
    backoff_.failed(platform::now_ns());
    return false;
  }
  lost_ = false;
  sequence_base_ = delivered_any_ ? last_delivered_ + 1 : 0;
  bump(counters_.reopened);
  return true;
}

std::uint64_t V4l2Camera::unit_sequence(std::uint32_t sequence, Field buffer_field) const {
  if (options_.field != Field::kAlternate) return sequence;
  // Fields: both fields of a frame carry the frame's sequence number.
  const std::uint64_t second = layout_ == Layout::kOneField && buffer_field != first_field_ ? 1 : 0;
  return 2 * static_cast<std::uint64_t>(sequence) + second;
}

void V4l2Camera::account_sequence(std::uint32_t sequence, Field buffer_field) noexcept {
  const std::uint64_t unit = unit_sequence(sequence, buffer_field);
  // A woven buffer in alternate mode holds two fields: the next buffer starts two units on.
  const std::uint64_t step =
      options_.field == Field::kAlternate && layout_ != Layout::kOneField ? 2 : 1;
  if (have_last_ && unit > last_unit_ && unit - last_unit_ <= kMaxPlausibleGap) {
    if (unit - last_unit_ > step) bump(counters_.drops, unit - last_unit_ - step);
  } else if (have_last_ && unit < last_unit_) {
    // The counter went backwards: the device restarted it. Continue our numbering after it.
    sequence_base_ = last_delivered_ + 1;
  }
  have_last_ = true;
  last_unit_ = unit;
}

V4l2Camera::Drain V4l2Camera::drain(v4l2_buffer& newest) noexcept {
  bool have = false;
  for (;;) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(VIDIOC_DQBUF, &b) < 0) {
      if (errno == EAGAIN) break;
      if (is_loss(errno)) {
        lose_device();
        return Drain::kLost;
      }
      set_error("%s: VIDIOC_DQBUF: %s", path_.c_str(), std::strerror(errno));
      if (have) (void)queue(newest.index);
      return Drain::kError;
    }
    if (b.index >= buffer_count_) {
      set_error("%s: VIDIOC_DQBUF returned buffer %u of %u", path_.c_str(), b.index, buffer_count_);
      if (have) (void)queue(newest.index);
      return Drain::kError;
    }
    const Field buffer_field = field_of_buffer(b.field);
    account_sequence(b.sequence, buffer_field);
    const bool compressed = format_.source_format == PixelFormat::kMjpeg;
    const std::uint64_t needed =
        static_cast<std::uint64_t>(bytesperline_) * static_cast<unsigned>(format_.source_height_px);
    const bool wrong_parity =
        layout_ == Layout::kOneField &&
        ((options_.field == Field::kTop && buffer_field != Field::kTop) ||
         (options_.field == Field::kBottom && buffer_field != Field::kBottom));
    if ((b.flags & V4L2_BUF_FLAG_ERROR) != 0) {
      bump(counters_.error_frames);
    } else if ((compressed && b.bytesused == 0) ||
               (!compressed && b.bytesused != 0 && b.bytesused < needed)) {
      bump(counters_.bad_frames);
    } else if (!wrong_parity) {
      if (have) {
        if (!queue(newest.index)) return lost_ ? Drain::kLost : Drain::kError;
        bump(counters_.superseded);
      }
      newest = b;
      have = true;
      continue;
    }
    if (!queue(b.index)) return lost_ ? Drain::kLost : Drain::kError;
  }
  return have ? Drain::kGot : Drain::kNone;
}

bool V4l2Camera::extract(const std::uint8_t* base, Layout layout, Field which,
                         std::uint8_t* dst) noexcept {
  const bool yuyv = format_.source_format == PixelFormat::kYuyv;
  const int w = format_.source_width_px;
  const int h = format_.source_height_px;
  const int stride = format_.source_format == PixelFormat::kMjpeg ? w : bytesperline_;
  auto rows = [&](int row0, int row_step, std::uint8_t* d, int d_stride, int n) {
    const std::uint8_t* s = base + static_cast<std::ptrdiff_t>(row0) * stride;
    if (yuyv) {
      yuyv_to_luma(s, stride * row_step, d, d_stride, w, n);
    } else {
      copy_luma(s, stride * row_step, d, d_stride, w, n);
    }
  };
  const int half = h / 2;
  if (which == Field::kInterlaced || which == Field::kProgressive) {
    // The whole buffer; sequential fields are woven back into a frame.
    if (layout == Layout::kSequentialTb || layout == Layout::kSequentialBt) {
      const int top0 = layout == Layout::kSequentialTb ? 0 : half;
      const int bottom0 = layout == Layout::kSequentialTb ? half : 0;
      rows(top0, 1, dst, 2 * w, half);
      rows(bottom0, 1, dst + w, 2 * w, half);
    } else {
      rows(0, 1, dst, w, h);
    }
    return true;
  }
  switch (layout) {
    case Layout::kWoven:
      rows(which == Field::kTop ? 0 : 1, 2, dst, w, half);
      return true;
    case Layout::kSequentialTb:
      rows(which == Field::kTop ? 0 : half, 1, dst, w, half);
      return true;
    case Layout::kSequentialBt:
      rows(which == Field::kTop ? half : 0, 1, dst, w, half);
      return true;
    case Layout::kOneField:
    case Layout::kProgressive:
      rows(0, 1, dst, w, h);
      return true;
  }
  return false;
}

Status V4l2Camera::deliver(const v4l2_buffer& b, FrameView& out) noexcept {
  const std::int64_t received = platform::now_ns();
  std::int64_t stamp = static_cast<std::int64_t>(b.timestamp.tv_sec) * kNsPerS +
                       static_cast<std::int64_t>(b.timestamp.tv_usec) * kNsPerUs;
  if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC || stamp <= 0 ||
      stamp > received) {
    // Not CLOCK_MONOTONIC, or impossible: our own receive time is the best we have.
    bump(counters_.timestamp_errors);
    stamp = received;
  }
  const std::uint8_t* base = static_cast<const std::uint8_t*>(buffers_[b.index].data);
  if (format_.source_format == PixelFormat::kMjpeg) {
    const cv::Mat encoded(1, static_cast<int>(b.bytesused), CV_8U, const_cast<std::uint8_t*>(base));
    try {
      mjpeg_->grey = cv::imdecode(encoded, cv::IMREAD_GRAYSCALE);
    } catch (...) {
      mjpeg_->grey.release();
    }
    if (mjpeg_->grey.cols != format_.source_width_px ||
        mjpeg_->grey.rows != format_.source_height_px || !mjpeg_->grey.isContinuous()) {
      bump(counters_.bad_frames);
      set_error("%s: MJPEG frame %u does not decode to %dx%d", path_.c_str(), b.sequence,
                format_.source_width_px, format_.source_height_px);
      (void)queue(b.index);
      return Status::kError;
    }
    base = mjpeg_->grey.data;
  }

  const bool alternate_split = options_.field == Field::kAlternate && layout_ != Layout::kOneField;
  const std::uint32_t slot = pool_.acquire();
  if (slot == LumaPool::kNoSlot) {
    bump(counters_.pool_exhausted);
    (void)queue(b.index);
    return Status::kPoolExhausted;
  }
  const std::uint32_t second_slot = alternate_split ? pool_.acquire() : LumaPool::kNoSlot;

  // Which part of the buffer goes out, and when it was taken.
  const Field second_field = first_field_ == Field::kTop ? Field::kBottom : Field::kTop;
  const std::int64_t first_t = stamp_start_of_exposure_ ? stamp : stamp - field_period_ns_;
  const std::int64_t second_t = stamp_start_of_exposure_ ? stamp + field_period_ns_ : stamp;
  Field which = Field::kInterlaced;
  std::int64_t t_ns = stamp;
  Field reported = format_.source_field;
  if (layout_ == Layout::kOneField) {
    which = Field::kProgressive;
    reported = field_of_buffer(b.field);
  } else if (options_.field == Field::kTop || options_.field == Field::kBottom) {
    which = options_.field == Field::kTop ? Field::kTop : Field::kBottom;
    reported = which;
    t_ns = which == first_field_ ? first_t : second_t;
  } else if (alternate_split) {
    which = first_field_;
    reported = first_field_;
    t_ns = first_t;
  } else if (layout_ == Layout::kProgressive) {
    which = Field::kProgressive;
  }
  const std::uint64_t unit = sequence_base_ + unit_sequence(b.sequence, field_of_buffer(b.field));

  std::uint8_t* dst = pool_.data(slot);
  if (alternate_split && second_slot == LumaPool::kNoSlot) {
    // One slot only: the newest field (the second) goes out, the first is superseded.
    extract(base, layout_, second_field, dst);
    bump(counters_.superseded);
    which = second_field;
    reported = second_field;
    t_ns = second_t;
  } else {
    extract(base, layout_, which, dst);
  }
  if (second_slot != LumaPool::kNoSlot) {
    extract(base, layout_, second_field, pool_.data(second_slot));
  }
  // The driver's buffer goes back at once: the luma is ours now.
  const bool requeued = queue(b.index);

  out = FrameView{.luma = dst,
                  .width_px = format_.width_px,
                  .height_px = format_.height_px,
                  .stride_bytes = format_.stride_bytes,
                  .t_ns = t_ns,
                  .received_t_ns = received,
                  .sequence = reported == second_field && alternate_split ? unit + 1 : unit,
                  .field = reported,
                  .slot = slot};
  if (second_slot != LumaPool::kNoSlot) {
    pending_ = out;
    pending_.luma = pool_.data(second_slot);
    pending_.slot = second_slot;
    pending_.t_ns = second_t;
    pending_.sequence = unit + 1;
    pending_.field = second_field;
    has_pending_ = true;
  }
  last_delivered_ = has_pending_ ? pending_.sequence : out.sequence;
  delivered_any_ = true;
  bump(counters_.frames);
  (void)requeued;  // a failed QBUF was recorded (device loss or error); this frame is still good
  return Status::kFrame;
}

Status V4l2Camera::next(FrameView& out, std::int64_t timeout_ns) noexcept {
  if (!started_) {
    set_error("%s: next() before start()", path_.c_str());
    return Status::kError;
  }
  const std::int64_t deadline = platform::now_ns() + std::max<std::int64_t>(timeout_ns, 0);
  for (;;) {
    if (lost_ && !try_reopen()) {
      const std::int64_t now = platform::now_ns();
      if (now >= deadline) return Status::kDeviceLost;
      platform::sleep_until_ns(std::min(deadline, backoff_.due_ns()));
      continue;
    }
    v4l2_buffer b{};
    switch (drain(b)) {
      case Drain::kGot:
        if (has_pending_) {
          // A newer frame replaces the waiting second field.
          pool_.release(pending_.slot);
          has_pending_ = false;
          bump(counters_.superseded);
        }
        return deliver(b, out);
      case Drain::kLost:
        continue;  // reopen attempts follow, within the timeout
      case Drain::kError:
        return Status::kError;
      case Drain::kNone:
        break;
    }
    if (has_pending_) {
      out = pending_;
      has_pending_ = false;
      bump(counters_.frames);
      return Status::kFrame;
    }
    const std::int64_t now = platform::now_ns();
    if (now >= deadline) {
      bump(counters_.timeouts);
      return Status::kTimeout;
    }
    if (!poll_reliable_) {
      platform::sleep_until_ns(std::min(deadline, now + kPollFallbackNs));
      continue;
    }
    pollfd p{.fd = fd_, .events = POLLIN, .revents = 0};
    const std::int64_t wait_ms = (deadline - now + kNsPerMs - 1) / kNsPerMs;
    const int r = ::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(wait_ms, INT32_MAX)));
    if (r < 0) {
      if (errno == EINTR) {
        bump(counters_.interrupted);
        continue;
      }
      set_error("%s: poll: %s", path_.c_str(), std::strerror(errno));
      return Status::kError;
    }
    if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
      // While streaming, an error on the node means the device is gone (or wedged): DQBUF tells
      // which; if it does not, start over with a reopen.
      v4l2_buffer probe{};
      const Drain d = drain(probe);
      if (d == Drain::kGot) return deliver(probe, out);
      if (d == Drain::kNone) {
        errno = EIO;
        lose_device();
      }
    }
  }
}

}  // namespace fbpf::drivers::camera
