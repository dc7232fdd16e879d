// The V4L2 camera's streaming side: start/stop, the reopen, DQBUF draining, the newest-frame
// policy, field extraction and conversion. The open and negotiation steps are in v4l2_open.cpp.
#include "drivers/camera/v4l2_camera.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <optional>

#include <linux/videodev2.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "drivers/camera/luma_convert.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::camera {

namespace {

using core::kNsPerMs;
using core::kNsPerS;
using core::kNsPerUs;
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
    } else if ((compressed && (b.bytesused == 0 || b.bytesused > buffers_[b.index].length)) ||
               (!compressed && b.bytesused != 0 && b.bytesused < needed)) {
      // A compressed frame is read up to bytesused: never past the mapped buffer.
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
