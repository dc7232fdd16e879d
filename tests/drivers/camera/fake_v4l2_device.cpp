#include "tests/drivers/camera/fake_v4l2_device.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <mutex>
#include <stdexcept>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/mman.h>
#include <umockdev.h>
#include <unistd.h>

#include "core/common/units.hpp"

namespace fbpf::test {

namespace {

using core::kNsPerS;
constexpr std::size_t kPageBytes = 4096;
constexpr std::uint8_t kPadByte = 0xEE;

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

template <class T>
void copy_name(T& dst, const char* src) {
  std::snprintf(reinterpret_cast<char*>(dst), sizeof dst, "%s", src);
}

}  // namespace

struct FakeV4l2Device::State {
  FakeV4l2Config config;
  std::string name;
  std::string syspath;
  UMockdevTestbed* testbed = nullptr;
  UMockdevIoctlBase* handler = nullptr;
  std::string node_path;  // the testbed's file behind /dev/<name>

  mutable std::mutex mutex;
  bool gone = false;
  // Format state.
  std::uint32_t fourcc = V4L2_PIX_FMT_YUYV;
  std::uint32_t field = V4L2_FIELD_INTERLACED;
  int width = 0, height = 0, bytesperline = 0;
  std::uint32_t sizeimage = 0;
  int input = 0;
  std::uint64_t standard = V4L2_STD_NTSC_M;
  std::uint64_t standard_set = 0;
  int input_set = -1;
  // Buffers.
  std::uint32_t count = 0;
  std::size_t buffer_bytes = 0;
  std::uint8_t* map = nullptr;
  std::size_t map_bytes = 0;
  struct Meta {
    bool queued = false, done = false;
    v4l2_buffer info{};
  };
  std::vector<Meta> buffers;
  std::deque<std::uint32_t> queued, done;
  // Streaming.
  bool streaming = false;
  std::int64_t t0_ns = 0;
  std::uint64_t k = 0;  // next frame (field) to complete
  std::uint32_t gap_offset = 0;
  bool on_demand_armed = true;
  // Faults and records.
  int eagain = 0, eintr = 0, errors = 0;
  std::vector<FakeFrameRecord> completed, dequeued;
  std::uint64_t lost_no_buffer = 0;
  int stream_ons = 0, opens = 0;

  [[nodiscard]] std::int64_t period_ns() const {
    return static_cast<std::int64_t>(static_cast<double>(kNsPerS) / config.rate_hz);
  }
  [[nodiscard]] bool has_format(std::uint32_t f) const {
    return std::find(config.formats.begin(), config.formats.end(), f) != config.formats.end();
  }

  void set_format(std::uint32_t want_fourcc, std::uint32_t want_field) {
    fourcc = has_format(want_fourcc) ? want_fourcc : config.formats.front();
    width = config.width_px;
    const bool alternate = want_field == V4L2_FIELD_ALTERNATE && config.alternate_supported;
    field = alternate ? static_cast<std::uint32_t>(V4L2_FIELD_ALTERNATE) : config.field;
    height = alternate ? config.height_px / 2 : config.height_px;
    const bool compressed = fourcc == V4L2_PIX_FMT_MJPEG;
    const int bpp = fourcc == V4L2_PIX_FMT_YUYV ? 2 : 1;
    bytesperline = compressed ? 0 : width * bpp + config.bytesperline_pad;
    sizeimage = compressed ? static_cast<std::uint32_t>(width * height * 2)
                           : static_cast<std::uint32_t>(bytesperline * height);
  }

  void free_buffers() {
    if (map != nullptr) {
      ::munmap(map, map_bytes);
      map = nullptr;
    }
    count = 0;
    buffers.clear();
    queued.clear();
    done.clear();
    streaming = false;
  }

  bool allocate(std::uint32_t n) {
    free_buffers();
    buffer_bytes = (sizeimage + kPageBytes - 1) / kPageBytes * kPageBytes;
    map_bytes = buffer_bytes * n;
    const int fd = ::open(node_path.c_str(), O_RDWR);
    if (fd < 0) return false;
    if (::ftruncate(fd, static_cast<off_t>(map_bytes)) != 0) {
      ::close(fd);
      return false;
    }
    void* p = ::mmap(nullptr, map_bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    if (p == MAP_FAILED) return false;
    map = static_cast<std::uint8_t*>(p);
    count = n;
    buffers.assign(n, Meta{});
    for (std::uint32_t i = 0; i < n; ++i) {
      v4l2_buffer& b = buffers[i].info;
      b.index = i;
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.length = static_cast<std::uint32_t>(buffer_bytes);
      b.m.offset = static_cast<std::uint32_t>(i * buffer_bytes);
    }
    return true;
  }

  // Draws frame `sequence` (or one field of it) into buffer `index`; returns bytesused.
  std::uint32_t draw(std::uint32_t index, std::uint32_t sequence, std::uint32_t buffer_field) {
    std::uint8_t* dst = map + static_cast<std::size_t>(index) * buffer_bytes;
    if (!config.fill_content) return sizeimage;
    // A field buffer holds every other line of the frame, starting at line 0 (top) or 1.
    const int row_step = field == V4L2_FIELD_ALTERNATE ? 2 : 1;
    const int row0 = field == V4L2_FIELD_ALTERNATE && buffer_field == V4L2_FIELD_BOTTOM ? 1 : 0;
    if (fourcc == V4L2_PIX_FMT_MJPEG) {
      cv::Mat grey(height, width, CV_8U);
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          grey.at<std::uint8_t>(y, x) = pattern(sequence, x, row0 + row_step * y);
        }
      }
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", grey, jpeg, {cv::IMWRITE_JPEG_QUALITY, 98});
      const std::size_t n = std::min<std::size_t>(jpeg.size(), buffer_bytes);
      std::memcpy(dst, jpeg.data(), n);
      return static_cast<std::uint32_t>(n);
    }
    for (int y = 0; y < height; ++y) {
      std::uint8_t* row =
          dst + static_cast<std::size_t>(y) * static_cast<std::size_t>(bytesperline);
      const int frame_y = row0 + row_step * y;
      if (fourcc == V4L2_PIX_FMT_YUYV) {
        for (int x = 0; x < width; ++x) {
          row[2 * x] = pattern(sequence, x, frame_y);
          // Chroma that differs from the luma everywhere: a wrong byte order shows.
          row[2 * x + 1] = static_cast<std::uint8_t>(pattern(sequence, x, frame_y) ^ 0x80);
        }
        std::memset(row + 2 * width, kPadByte, static_cast<std::size_t>(bytesperline - 2 * width));
      } else {
        for (int x = 0; x < width; ++x)
          row[x] = pattern(sequence, x, frame_y);
        std::memset(row + width, kPadByte, static_cast<std::size_t>(bytesperline - width));
      }
    }
    return sizeimage;
  }

  void complete_frame(std::int64_t t_ns) {
    const bool alternate = field == V4L2_FIELD_ALTERNATE;
    // NTSC sends the bottom field first.
    const std::uint32_t buffer_field =
        alternate ? static_cast<std::uint32_t>(k % 2 == 0 ? V4L2_FIELD_BOTTOM : V4L2_FIELD_TOP)
                  : field;
    const auto sequence = static_cast<std::uint32_t>((alternate ? k / 2 : k) + gap_offset);
    ++k;
    if (queued.empty()) {
      ++lost_no_buffer;
      return;
    }
    const std::uint32_t index = queued.front();
    queued.pop_front();
    Meta& m = buffers[index];
    m.queued = false;
    m.done = true;
    const bool error = errors > 0;
    if (error) --errors;
    m.info.bytesused = error ? 0 : draw(index, sequence, buffer_field);
    m.info.flags = config.timestamp_flags | V4L2_BUF_FLAG_DONE | (error ? V4L2_BUF_FLAG_ERROR : 0);
    m.info.field = buffer_field;
    m.info.sequence = sequence;
    m.info.timestamp.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
    m.info.timestamp.tv_usec = static_cast<suseconds_t>((t_ns % kNsPerS) / 1000);
    done.push_back(index);
    completed.push_back({sequence, (t_ns / 1000) * 1000, buffer_field, error});
  }

  // Completes every frame due by now (in time order).
  void advance() {
    if (!streaming || config.rate_hz <= 0.0) return;
    const std::int64_t now = now_ns();
    const std::int64_t period = period_ns();
    while (t0_ns + static_cast<std::int64_t>(k) * period <= now) {
      complete_frame(t0_ns + static_cast<std::int64_t>(k) * period);
    }
  }

  gboolean handle(UMockdevIoctlClient* client);
};

namespace {

gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer state) {
  return static_cast<FakeV4l2Device::State*>(state)->handle(client);
}

void on_vanished(UMockdevIoctlBase*, UMockdevIoctlClient*, gpointer state) {
  // The file handle that owned the queue closed: the kernel stops streaming and frees buffers.
  auto* s = static_cast<FakeV4l2Device::State*>(state);
  std::lock_guard lock(s->mutex);
  s->free_buffers();
}

void on_connected(UMockdevIoctlBase*, UMockdevIoctlClient*, gpointer state) {
  auto* s = static_cast<FakeV4l2Device::State*>(state);
  std::lock_guard lock(s->mutex);
  ++s->opens;
}

}  // namespace

gboolean FakeV4l2Device::State::handle(UMockdevIoctlClient* client) {
  const unsigned long request = umockdev_ioctl_client_get_request(client);
  std::lock_guard lock(mutex);
  advance();
  // V4L2 request codes carry their argument's size: resolve it once.
  UMockdevIoctlData* holder = nullptr;
  if (_IOC_SIZE(request) > 0) {
    holder = umockdev_ioctl_data_resolve(umockdev_ioctl_client_get_arg(client), 0,
                                         _IOC_SIZE(request), nullptr);
  }
  void* arg = holder != nullptr ? holder->data : nullptr;
  long result = 0;
  int err = 0;
  auto fail = [&](int e) {
    result = -1;
    err = e;
  };
  if (gone) {
    fail(ENODEV);
  } else if (eintr > 0) {
    --eintr;
    fail(EINTR);
  } else if (arg == nullptr) {
    fail(EFAULT);
  } else {
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        std::memset(c, 0, sizeof *c);
        copy_name(c->driver, "fakegrab");
        copy_name(c->card, "fbpf fake analog grabber");
        copy_name(c->bus_info, "usb-fake-1");
        c->version = 0x060100;
        c->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
        break;
      }
      case VIDIOC_ENUMINPUT: {
        auto* in = static_cast<v4l2_input*>(arg);
        if (in->index > 1) {
          fail(EINVAL);
          break;
        }
        const std::uint32_t index = in->index;
        std::memset(in, 0, sizeof *in);
        in->index = index;
        copy_name(in->name, index == 0 ? "Composite" : "S-Video");
        in->type = V4L2_INPUT_TYPE_CAMERA;
        in->std = config.analog ? (V4L2_STD_NTSC | V4L2_STD_PAL) : 0;
        break;
      }
      case VIDIOC_G_INPUT:
        *static_cast<int*>(arg) = input;
        break;
      case VIDIOC_S_INPUT: {
        const int want = *static_cast<int*>(arg);
        if (want < 0 || want > 1) {
          fail(EINVAL);
        } else {
          input = input_set = want;
        }
        break;
      }
      case VIDIOC_G_STD:
        if (!config.analog) {
          fail(ENODATA);
        } else {
          *static_cast<v4l2_std_id*>(arg) = standard;
        }
        break;
      case VIDIOC_S_STD:
        if (!config.analog) {
          fail(ENODATA);
        } else {
          standard = standard_set = *static_cast<v4l2_std_id*>(arg);
        }
        break;
      case VIDIOC_ENUM_FMT: {
        auto* d = static_cast<v4l2_fmtdesc*>(arg);
        if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || d->index >= config.formats.size()) {
          fail(EINVAL);
          break;
        }
        const std::uint32_t f = config.formats[d->index];
        d->pixelformat = f;
        d->flags = f == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
        copy_name(d->description, f == V4L2_PIX_FMT_YUYV   ? "YUYV 4:2:2"
                                  : f == V4L2_PIX_FMT_GREY ? "8-bit Greyscale"
                                                           : "Motion-JPEG");
        break;
      }
      case VIDIOC_ENUM_FRAMESIZES: {
        auto* fs = static_cast<v4l2_frmsizeenum*>(arg);
        if (fs->index != 0 || !has_format(fs->pixel_format)) {
          fail(EINVAL);
          break;
        }
        fs->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        fs->discrete.width = static_cast<std::uint32_t>(config.width_px);
        fs->discrete.height = static_cast<std::uint32_t>(config.height_px);
        break;
      }
      case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* iv = static_cast<v4l2_frmivalenum*>(arg);
        if (iv->index != 0 || !has_format(iv->pixel_format)) {
          fail(EINVAL);
          break;
        }
        iv->type = V4L2_FRMIVAL_TYPE_DISCRETE;
        iv->discrete.numerator = 1001;
        iv->discrete.denominator = 30000;
        break;
      }
      case VIDIOC_G_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        p->parm.capture.timeperframe.numerator = 1001;
        p->parm.capture.timeperframe.denominator = 30000;
        break;
      }
      case VIDIOC_QUERYCTRL: {
        auto* q = static_cast<v4l2_queryctrl*>(arg);
        const std::uint32_t id = q->id;
        const bool next = (id & V4L2_CTRL_FLAG_NEXT_CTRL) != 0;
        const std::uint32_t base = id & ~V4L2_CTRL_FLAG_NEXT_CTRL;
        if ((next && base < V4L2_CID_BRIGHTNESS) || (!next && base == V4L2_CID_BRIGHTNESS)) {
          std::memset(q, 0, sizeof *q);
          q->id = V4L2_CID_BRIGHTNESS;
          q->type = V4L2_CTRL_TYPE_INTEGER;
          copy_name(q->name, "Brightness");
          q->maximum = 255;
          q->step = 1;
          q->default_value = 128;
        } else {
          fail(EINVAL);
        }
        break;
      }
      case VIDIOC_G_CTRL: {
        auto* c = static_cast<v4l2_control*>(arg);
        if (c->id == V4L2_CID_BRIGHTNESS) {
          c->value = 128;
        } else {
          fail(EINVAL);
        }
        break;
      }
      case VIDIOC_G_FMT:
      case VIDIOC_S_FMT:
      case VIDIOC_TRY_FMT: {
        auto* f = static_cast<v4l2_format*>(arg);
        if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) {
          fail(EINVAL);
          break;
        }
        if (request == VIDIOC_S_FMT && count > 0) {
          fail(EBUSY);
          break;
        }
        if (request == VIDIOC_S_FMT) set_format(f->fmt.pix.pixelformat, f->fmt.pix.field);
        std::memset(&f->fmt.pix, 0, sizeof f->fmt.pix);
        f->fmt.pix.width = static_cast<std::uint32_t>(width);
        f->fmt.pix.height = static_cast<std::uint32_t>(height);
        f->fmt.pix.pixelformat = fourcc;
        f->fmt.pix.field = field;
        f->fmt.pix.bytesperline = static_cast<std::uint32_t>(bytesperline);
        f->fmt.pix.sizeimage = sizeimage;
        f->fmt.pix.colorspace = V4L2_COLORSPACE_SMPTE170M;
        break;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (r->memory != V4L2_MEMORY_MMAP || r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) {
          fail(EINVAL);
        } else if (streaming) {
          fail(EBUSY);
        } else if (r->count == 0) {
          free_buffers();
        } else {
          // At least 2 (as drivers do), unless the card has fewer to give.
          const std::uint32_t n =
              std::min(std::max<std::uint32_t>(r->count, 2), config.max_buffers);
          if (!allocate(n)) {
            fail(ENOMEM);
          } else {
            r->count = n;
          }
        }
        break;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= count) {
          fail(EINVAL);
          break;
        }
        const Meta& m = buffers[b->index];
        *b = m.info;
        b->flags = config.timestamp_flags | (m.queued ? V4L2_BUF_FLAG_QUEUED : 0) |
                   (m.done ? V4L2_BUF_FLAG_DONE : 0);
        break;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= count || buffers[b->index].queued || buffers[b->index].done ||
            b->memory != V4L2_MEMORY_MMAP) {
          fail(EINVAL);
          break;
        }
        buffers[b->index].queued = true;
        queued.push_back(b->index);
        b->flags = config.timestamp_flags | V4L2_BUF_FLAG_QUEUED;
        break;
      }
      case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (!streaming) {
          fail(EINVAL);
          break;
        }
        if (eagain > 0) {
          --eagain;
          fail(EAGAIN);
          break;
        }
        // On demand: one frame per drain, i.e. after the client has seen EAGAIN (a client
        // that drains until EAGAIN would otherwise never stop).
        if (config.rate_hz <= 0.0 && done.empty() && !queued.empty() && on_demand_armed) {
          complete_frame(now_ns());
          on_demand_armed = false;
        }
        if (done.empty()) {
          on_demand_armed = true;
          fail(EAGAIN);
          break;
        }
        const std::uint32_t index = done.front();
        done.pop_front();
        buffers[index].done = false;
        *b = buffers[index].info;
        dequeued.push_back({b->sequence,
                            static_cast<std::int64_t>(b->timestamp.tv_sec) * kNsPerS +
                                static_cast<std::int64_t>(b->timestamp.tv_usec) * 1000,
                            b->field, (b->flags & V4L2_BUF_FLAG_ERROR) != 0});
        break;
      }
      case VIDIOC_STREAMON:
        if (count == 0) {
          fail(EINVAL);
        } else if (!streaming) {
          streaming = true;
          t0_ns = now_ns();
          k = 0;
          gap_offset = 0;
          ++stream_ons;
        }
        break;
      case VIDIOC_STREAMOFF:
        streaming = false;
        queued.clear();
        done.clear();
        for (Meta& m : buffers)
          m.queued = m.done = false;
        break;
      default:
        fail(ENOTTY);
        break;
    }
  }
  umockdev_ioctl_client_complete(client, result, err);
  if (holder != nullptr) g_object_unref(holder);
  return TRUE;
}

bool FakeV4l2Device::preload_active() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find("libumockdev-preload") != std::string::npos) return true;
  }
  return false;
}

std::unique_ptr<FakeV4l2Device> FakeV4l2Device::create(const FakeV4l2Config& config,
                                                       const std::string& name) {
  std::unique_ptr<FakeV4l2Device> device(new FakeV4l2Device());
  auto s = std::make_unique<State>();
  s->config = config;
  if (s->config.formats.empty()) s->config.formats = {V4L2_PIX_FMT_YUYV};
  s->name = name;
  s->set_format(s->config.formats.front(), V4L2_FIELD_INTERLACED);
  s->testbed = umockdev_testbed_new();
  gchar* root = umockdev_testbed_get_root_dir(s->testbed);  // a copy: ours to free
  s->node_path = std::string(root) + "/dev/" + name;
  g_free(root);
  s->handler = umockdev_ioctl_base_new();
  g_signal_connect(s->handler, "handle-ioctl", G_CALLBACK(on_ioctl), s.get());
  g_signal_connect(s->handler, "client-vanished", G_CALLBACK(on_vanished), s.get());
  g_signal_connect(s->handler, "client-connected", G_CALLBACK(on_connected), s.get());
  device->state_ = std::move(s);
  device->reappear();
  return device;
}

void FakeV4l2Device::reappear() {
  State& s = *state_;
  const std::string description =
      "P: /devices/pci0000:00/0000:00:14.0/usb1/1-1/1-1:1.0/video4linux/" + s.name +
      "\nN: " + s.name + "=00\nE: DEVNAME=/dev/" + s.name +
      "\nE: SUBSYSTEM=video4linux\nE: MAJOR=81\nE: MINOR=0\nA: name=" +
      "fbpf fake analog grabber\nA: dev=81:0\n";
  GError* error = nullptr;
  if (!umockdev_testbed_add_from_string(s.testbed, description.c_str(), &error)) {
    const std::string why = error ? error->message : "?";
    if (error) g_error_free(error);
    throw std::runtime_error("umockdev: cannot add the fake V4L2 device: " + why);
  }
  s.syspath = "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-1/1-1:1.0/video4linux/" + s.name;
  if (!umockdev_testbed_attach_ioctl(s.testbed, ("/dev/" + s.name).c_str(), s.handler, &error)) {
    const std::string why = error ? error->message : "?";
    if (error) g_error_free(error);
    throw std::runtime_error("umockdev: cannot attach the V4L2 ioctl handler: " + why);
  }
  std::lock_guard lock(s.mutex);
  s.free_buffers();
  s.gone = false;
  s.set_format(s.config.formats.front(), V4L2_FIELD_INTERLACED);
}

void FakeV4l2Device::vanish() {
  State& s = *state_;
  {
    std::lock_guard lock(s.mutex);
    s.gone = true;
    s.free_buffers();
  }
  umockdev_testbed_uevent(s.testbed, s.syspath.c_str(), "remove");
  umockdev_testbed_detach_ioctl(s.testbed, ("/dev/" + s.name).c_str(), nullptr);
  umockdev_testbed_remove_device(s.testbed, s.syspath.c_str());
}

FakeV4l2Device::~FakeV4l2Device() {
  if (!state_) return;
  {
    std::lock_guard lock(state_->mutex);
    state_->free_buffers();
  }
  g_object_unref(state_->testbed);
  g_object_unref(state_->handler);
}

std::string FakeV4l2Device::dev_path() const {
  return "/dev/" + state_->name;
}

void FakeV4l2Device::inject_sequence_gap(std::uint32_t frames) {
  std::lock_guard lock(state_->mutex);
  state_->gap_offset += frames;
}
void FakeV4l2Device::inject_eagain(int count) {
  std::lock_guard lock(state_->mutex);
  state_->eagain += count;
}
void FakeV4l2Device::inject_eintr(int count) {
  std::lock_guard lock(state_->mutex);
  state_->eintr += count;
}
void FakeV4l2Device::inject_error_frames(int count) {
  std::lock_guard lock(state_->mutex);
  state_->errors += count;
}
std::vector<FakeFrameRecord> FakeV4l2Device::completed() const {
  std::lock_guard lock(state_->mutex);
  return state_->completed;
}
std::vector<FakeFrameRecord> FakeV4l2Device::dequeued() const {
  std::lock_guard lock(state_->mutex);
  return state_->dequeued;
}
std::uint64_t FakeV4l2Device::lost_no_buffer() const {
  std::lock_guard lock(state_->mutex);
  return state_->lost_no_buffer;
}
int FakeV4l2Device::eintr_pending() const {
  std::lock_guard lock(state_->mutex);
  return state_->eintr;
}
int FakeV4l2Device::eagain_pending() const {
  std::lock_guard lock(state_->mutex);
  return state_->eagain;
}
int FakeV4l2Device::stream_ons() const {
  std::lock_guard lock(state_->mutex);
  return state_->stream_ons;
}
int FakeV4l2Device::opens() const {
  std::lock_guard lock(state_->mutex);
  return state_->opens;
}
std::uint64_t FakeV4l2Device::standard_set() const {
  std::lock_guard lock(state_->mutex);
  return state_->standard_set;
}
int FakeV4l2Device::input_set() const {
  std::lock_guard lock(state_->mutex);
  return state_->input_set;
}

}  // namespace fbpf::test
