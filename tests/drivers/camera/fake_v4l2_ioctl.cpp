// What the fake V4L2 card answers to each ioctl (fake_v4l2_device.hpp): capabilities, inputs
// and standards, formats and frame sizes, controls, buffers, streaming and the injected faults.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <mutex>

#include <linux/videodev2.h>
#include <umockdev.h>

#include "tests/drivers/camera/fake_v4l2_state.hpp"

namespace fbpf::test {

namespace {

template <class T>
void copy_name(T& dst, const char* src) {
  std::snprintf(reinterpret_cast<char*>(dst), sizeof dst, "%s", src);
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
  // ENUM_FRAMESIZES and ENUM_FRAMEINTERVALS list one discrete entry (index 0) for each format
  // offered; anything else is EINVAL.
  const auto listed = [&](const auto* query) {
    if (query->index != 0 || !has_format(query->pixel_format)) {
      fail(EINVAL);
      return false;
    }
    return true;
  };
  if (gone) {
    fail(ENODEV);
  } else if (counts.eintr_pending > 0) {
    --counts.eintr_pending;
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
          input = counts.input_set = want;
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
          standard = counts.standard_set = *static_cast<v4l2_std_id*>(arg);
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
        if (!listed(fs)) break;
        fs->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        fs->discrete.width = static_cast<std::uint32_t>(config.width_px);
        fs->discrete.height = static_cast<std::uint32_t>(config.height_px);
        break;
      }
      case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* iv = static_cast<v4l2_frmivalenum*>(arg);
        if (!listed(iv)) break;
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
        if (counts.eagain_pending > 0) {
          --counts.eagain_pending;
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
          ++counts.stream_ons;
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

}  // namespace fbpf::test
