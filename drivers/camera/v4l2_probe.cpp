#include "drivers/camera/v4l2_probe.hpp"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

namespace fbpf::drivers::camera {

namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r = 0;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

std::string text(const std::uint8_t* s, std::size_t n) {
  return std::string(reinterpret_cast<const char*>(s),
                     strnlen(reinterpret_cast<const char*>(s), n));
}

const char* field_text(std::uint32_t field) {
  switch (field) {
    case V4L2_FIELD_NONE:
      return "none (progressive)";
    case V4L2_FIELD_TOP:
      return "top";
    case V4L2_FIELD_BOTTOM:
      return "bottom";
    case V4L2_FIELD_INTERLACED:
      return "interlaced";
    case V4L2_FIELD_SEQ_TB:
      return "seq-tb";
    case V4L2_FIELD_SEQ_BT:
      return "seq-bt";
    case V4L2_FIELD_ALTERNATE:
      return "alternate";
    case V4L2_FIELD_INTERLACED_TB:
      return "interlaced-tb";
    case V4L2_FIELD_INTERLACED_BT:
      return "interlaced-bt";
    default:
      return "?";
  }
}

void add_rates(int fd, std::uint32_t fourcc, V4l2Probe::Size& size) {
  for (std::uint32_t i = 0;; ++i) {
    v4l2_frmivalenum iv{};
    iv.index = i;
    iv.pixel_format = fourcc;
    iv.width = static_cast<std::uint32_t>(size.width_px);
    iv.height = static_cast<std::uint32_t>(size.height_px);
    if (xioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) < 0) return;
    if (iv.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      if (iv.discrete.numerator != 0) {
        size.rates_hz.push_back(static_cast<double>(iv.discrete.denominator) /
                                iv.discrete.numerator);
      }
    } else {
      if (iv.stepwise.min.numerator != 0 && iv.stepwise.max.numerator != 0) {
        size.rates_hz.push_back(static_cast<double>(iv.stepwise.max.denominator) /
                                iv.stepwise.max.numerator);
        size.rates_hz.push_back(static_cast<double>(iv.stepwise.min.denominator) /
                                iv.stepwise.min.numerator);
      }
      return;
    }
  }
}

}  // namespace

std::string fourcc_text(std::uint32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((f >> (8 * i)) & 0xFF);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

Expected<V4l2Probe> probe_v4l2(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return make_error(path + ": open: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};

  V4l2Probe p;
  v4l2_capability cap{};
  if (xioctl(fd, VIDIOC_QUERYCAP, &cap) < 0) {
    return make_error(path + ": VIDIOC_QUERYCAP: " + std::strerror(errno) + " (not V4L2?)");
  }
  p.driver = text(cap.driver, sizeof cap.driver);
  p.card = text(cap.card, sizeof cap.card);
  p.bus_info = text(cap.bus_info, sizeof cap.bus_info);
  p.capabilities = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  const std::pair<std::uint32_t, const char*> names[] = {
      {V4L2_CAP_VIDEO_CAPTURE, "video-capture"},
      {V4L2_CAP_STREAMING, "streaming"},
      {V4L2_CAP_READWRITE, "read-write"},
      {V4L2_CAP_TUNER, "tuner"},
      {V4L2_CAP_AUDIO, "audio"},
      {V4L2_CAP_VIDEO_CAPTURE_MPLANE, "capture-mplane"},
      {V4L2_CAP_META_CAPTURE, "meta-capture"}};
  for (const auto& [bit, name] : names) {
    if (p.capabilities & bit) p.capability_names.emplace_back(name);
  }

  for (std::uint32_t i = 0;; ++i) {
    v4l2_input in{};
    in.index = i;
    if (xioctl(fd, VIDIOC_ENUMINPUT, &in) < 0) break;
    V4l2Probe::Input input{
        .index = static_cast<int>(i), .name = text(in.name, sizeof in.name), .analog = in.std != 0};
    if (in.std & V4L2_STD_NTSC) input.standards += "NTSC ";
    if (in.std & V4L2_STD_PAL) input.standards += "PAL ";
    if (in.std & V4L2_STD_SECAM) input.standards += "SECAM ";
    p.inputs.push_back(std::move(input));
  }
  int current = -1;
  if (xioctl(fd, VIDIOC_G_INPUT, &current) == 0) p.current_input = current;
  v4l2_std_id standard = 0;
  if (xioctl(fd, VIDIOC_G_STD, &standard) == 0) {
    p.current_standard = (standard & V4L2_STD_525_60) ? "525-line (NTSC family)"
                         : standard != 0              ? "625-line (PAL/SECAM family)"
                                                      : "none";
  }

  for (std::uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd, VIDIOC_ENUM_FMT, &d) < 0) break;
    V4l2Probe::PixelFormatInfo f{.fourcc = fourcc_text(d.pixelformat),
                                 .description = text(d.description, sizeof d.description),
                                 .compressed = (d.flags & V4L2_FMT_FLAG_COMPRESSED) != 0};
    for (std::uint32_t j = 0;; ++j) {
      v4l2_frmsizeenum fs{};
      fs.index = j;
      fs.pixel_format = d.pixelformat;
      if (xioctl(fd, VIDIOC_ENUM_FRAMESIZES, &fs) < 0) break;
      if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        V4l2Probe::Size s{.width_px = static_cast<int>(fs.discrete.width),
                          .height_px = static_cast<int>(fs.discrete.height)};
        add_rates(fd, d.pixelformat, s);
        f.sizes.push_back(std::move(s));
      } else {
        V4l2Probe::Size s{.width_px = static_cast<int>(fs.stepwise.max_width),
                          .height_px = static_cast<int>(fs.stepwise.max_height)};
        add_rates(fd, d.pixelformat, s);
        f.sizes.push_back(std::move(s));
        break;
      }
    }
    p.formats.push_back(std::move(f));
  }

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd, VIDIOC_G_FMT, &fmt) == 0) {
    const auto& pix = fmt.fmt.pix;
    p.current_format = std::to_string(pix.width) + "x" + std::to_string(pix.height) + " " +
                       fourcc_text(pix.pixelformat) + " field " + field_text(pix.field) +
                       " bytesperline " + std::to_string(pix.bytesperline) + " sizeimage " +
                       std::to_string(pix.sizeimage);
  }

  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (xioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    if ((q.flags & V4L2_CTRL_FLAG_DISABLED) == 0 && q.type != V4L2_CTRL_TYPE_CTRL_CLASS) {
      V4l2Probe::Control c{.name = text(q.name, sizeof q.name),
                           .minimum = q.minimum,
                           .maximum = q.maximum,
                           .step = q.step,
                           .default_value = q.default_value};
      v4l2_control value{};
      value.id = q.id;
      if (xioctl(fd, VIDIOC_G_CTRL, &value) == 0) c.value = value.value;
      p.controls.push_back(std::move(c));
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }

  // The timestamp flags are visible on a buffer: request one, query it, free it.
  v4l2_requestbuffers req{};
  req.count = 1;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  p.timestamp_clock = "unknown (REQBUFS refused)";
  if (xioctl(fd, VIDIOC_REQBUFS, &req) == 0 && req.count > 0) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = 0;
    if (xioctl(fd, VIDIOC_QUERYBUF, &b) == 0) {
      const auto clock = b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK;
      p.timestamp_clock = clock == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC ? "monotonic"
                          : clock == V4L2_BUF_FLAG_TIMESTAMP_COPY    ? "copy"
                                                                     : "unknown";
      p.timestamp_source = (b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE
                               ? "start of exposure"
                               : "end of frame";
    }
    req.count = 0;
    (void)xioctl(fd, VIDIOC_REQBUFS, &req);
  }
  return p;
}

}  // namespace fbpf::drivers::camera
