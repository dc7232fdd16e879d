#include "drivers/camera/sim_camera.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "drivers/camera/sim_stream.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::camera {

namespace {
using core::kNsPerMs;
// A frame that has begun to arrive completes within this, or the sender is considered stuck.
constexpr std::int64_t kFrameCompletionNs = core::kNsPerS;
}  // namespace

SimCamera::SimCamera(std::string socket_path, const Options& options)
    : path_(std::move(socket_path)), options_(options) {}

SimCamera::~SimCamera() {
  stop();
}

void SimCamera::close_socket() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

void SimCamera::stop() noexcept {
  close_socket();
  lost_ = false;
}

void SimCamera::lose(const char* why) noexcept {
  close_socket();
  if (!lost_) {
    bump(counters_.device_lost);
    std::snprintf(error_, sizeof error_, "sim://%s: %s; reconnecting with back-off", path_.c_str(),
                  why);
  }
  lost_ = true;
  backoff_.lost(platform::now_ns());
}

bool SimCamera::connect_socket() noexcept {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof addr.sun_path) {
    std::snprintf(error_, sizeof error_, "sim://%s: socket path too long", path_.c_str());
    return false;
  }
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0 || ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    std::snprintf(error_, sizeof error_, "sim://%s: connect: %s", path_.c_str(),
                  std::strerror(errno));
    close_socket();
    return false;
  }
  return read_announcement(platform::now_ns() + kAnnounceTimeoutNs);
}

SimCamera::Read SimCamera::read_exact(std::uint8_t* data, std::size_t size,
                                      std::int64_t deadline_ns, bool may_be_empty) noexcept {
  std::size_t got = 0;
  while (got < size) {
    const ssize_t n = ::recv(fd_, data + got, size - got, 0);
    if (n > 0) {
      got += static_cast<std::size_t>(n);
      continue;
    }
    if (n == 0) return Read::kClosed;
    if (errno == EINTR) {
      bump(counters_.interrupted);
      continue;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK) return Read::kClosed;
    if (got == 0 && may_be_empty) return Read::kNothing;
    // Part of a message is here: the rest follows shortly.
    const std::int64_t now = platform::now_ns();
    if (now >= deadline_ns) return Read::kTimeout;
    pollfd p{.fd = fd_, .events = POLLIN, .revents = 0};
    const int r = ::poll(&p, 1, static_cast<int>((deadline_ns - now + kNsPerMs - 1) / kNsPerMs));
    if (r < 0 && errno == EINTR) bump(counters_.interrupted);
  }
  return Read::kDone;
}

SimCamera::Read SimCamera::read_payload(std::uint8_t* dst, const sim_stream::Header& h,
                                        std::int64_t deadline_ns) noexcept {
  // The slot holds width x height; a wider stride on the wire is row padding, read past.
  const auto width = static_cast<std::size_t>(h.width_px);
  const auto padding = static_cast<std::size_t>(h.stride_bytes) - width;
  if (padding == 0) return read_exact(dst, h.payload_bytes, deadline_ns, false);
  for (int y = 0; y < h.height_px; ++y) {
    Read r = read_exact(dst + static_cast<std::size_t>(y) * width, width, deadline_ns, false);
    if (r == Read::kDone) r = read_exact(padding_.data(), padding, deadline_ns, false);
    if (r != Read::kDone) return r;
  }
  return Read::kDone;
}

bool SimCamera::read_announcement(std::int64_t deadline_ns) noexcept {
  std::uint8_t raw[sim_stream::kHeaderBytes];
  if (read_exact(raw, sizeof raw, deadline_ns, false) != Read::kDone) {
    std::snprintf(error_, sizeof error_, "sim://%s: no format announcement from the sender",
                  path_.c_str());
    close_socket();
    return false;
  }
  sim_stream::Header h;
  const auto err = sim_stream::decode(raw, sizeof raw, h);
  if (err != sim_stream::DecodeError::kOk || h.kind != sim_stream::Kind::kFormat) {
    bump(counters_.bad_frames);
    std::snprintf(error_, sizeof error_, "sim://%s: bad announcement: %s", path_.c_str(),
                  err != sim_stream::DecodeError::kOk ? sim_stream::to_string(err)
                                                      : "expected a format message");
    close_socket();
    return false;
  }
  if (started_ && (h.width_px != format_.width_px || h.height_px != format_.height_px)) {
    std::snprintf(error_, sizeof error_, "sim://%s: sender changed the size to %dx%d",
                  path_.c_str(), h.width_px, h.height_px);
    close_socket();
    return false;
  }
  if (!started_) {
    format_.width_px = format_.source_width_px = h.width_px;
    format_.height_px = format_.source_height_px = h.height_px;
    format_.stride_bytes = format_.source_stride_bytes = h.width_px;
    format_.source_size_bytes = static_cast<std::uint32_t>(h.width_px * h.height_px);
    format_.source_format = PixelFormat::kGrey;
    format_.source_field = h.field;
    format_.rate_hz = 0.0;  // the sender's pace
    format_.description = "simulator stream at " + path_;
  }
  return true;
}

Expected<void> SimCamera::start() {
  if (started_) return {};
  if (!connect_socket()) return make_error(error_);
  const std::size_t frame_bytes =
      static_cast<std::size_t>(format_.width_px) * static_cast<std::size_t>(format_.height_px);
  pool_.reset(static_cast<std::uint32_t>(options_.pool_slots), frame_bytes);
  scratch_.assign(frame_bytes, 0);
  padding_.assign(static_cast<std::size_t>(sim_stream::kMaxStrideBytes), 0);
  backoff_.configure(options_.reopen_min_ms, options_.reopen_max_ms);
  started_ = true;
  return {};
}

Status SimCamera::next(FrameView& out, std::int64_t timeout_ns) noexcept {
  if (!started_) return refuse_before_start("sim://", path_.c_str());
  const std::int64_t deadline = platform::now_ns() + std::max<std::int64_t>(timeout_ns, 0);
  std::uint32_t held = LumaPool::kNoSlot;  // the newest complete frame so far
  FrameView newest{};
  bool exhausted = false;
  for (;;) {
    if (lost_) {
      if (held != LumaPool::kNoSlot) break;  // deliver what arrived before the loss
      const std::int64_t now = platform::now_ns();
      if (backoff_.due(now)) {
        if (connect_socket()) {
          lost_ = false;
          have_last_ = false;
          bump(counters_.reopened);
          continue;
        }
        backoff_.failed(now);
      }
      if (now >= deadline) return Status::kDeviceLost;
      platform::sleep_until_ns(std::min(deadline, backoff_.due_ns()));
      continue;
    }
    // Drain every complete message that is already here, keeping the newest frame.
    std::uint8_t raw[sim_stream::kHeaderBytes];
    const Read r = read_exact(raw, sizeof raw, platform::now_ns() + kFrameCompletionNs, true);
    if (r == Read::kDone) {
      sim_stream::Header h;
      const auto err = sim_stream::decode(raw, sizeof raw, h);
      if (err != sim_stream::DecodeError::kOk || h.kind != sim_stream::Kind::kFrame ||
          h.width_px != format_.width_px || h.height_px != format_.height_px) {
        bump(counters_.bad_frames);
        lose(err != sim_stream::DecodeError::kOk ? sim_stream::to_string(err)
                                                 : "frame does not match the announced format");
        continue;
      }
      // Read into a fresh slot; with none free, over the older frame we hold (superseded anyway).
      std::uint32_t slot = pool_.acquire();
      if (slot == LumaPool::kNoSlot) slot = held;
      // Every slot held by the consumer: the payload is read past, into the scratch frame.
      std::uint8_t* dst = slot == LumaPool::kNoSlot ? scratch_.data() : pool_.data(slot);
      const Read p = read_payload(dst, h, platform::now_ns() + kFrameCompletionNs);
      if (p != Read::kDone) {
        if (slot != LumaPool::kNoSlot) pool_.release(slot);  // partly overwritten
        if (slot == held) held = LumaPool::kNoSlot;
        lose(p == Read::kClosed ? "sender closed the stream" : "frame payload stalled");
        continue;
      }
      if (slot == LumaPool::kNoSlot) {
        bump(counters_.pool_exhausted);
        exhausted = true;
        continue;
      }
      if (held != LumaPool::kNoSlot && held != slot) {
        pool_.release(held);
      }
      if (held != LumaPool::kNoSlot) bump(counters_.superseded);
      held = slot;
      if (have_last_ && h.sequence > last_sequence_ + 1) {
        bump(counters_.drops, h.sequence - last_sequence_ - 1);
      }
      have_last_ = true;
      last_sequence_ = h.sequence;
      newest = FrameView{.luma = pool_.data(slot),
                         .width_px = h.width_px,
                         .height_px = h.height_px,
                         .stride_bytes = h.width_px,
                         .t_ns = h.t_ns,
                         .received_t_ns = platform::now_ns(),
                         .sequence = h.sequence,
                         .field = h.field,
                         .slot = slot};
      continue;
    }
    if (r == Read::kClosed || r == Read::kTimeout) {
      lose(r == Read::kClosed ? "sender closed the stream" : "frame header stalled");
      if (held != LumaPool::kNoSlot) break;  // deliver what we have
      continue;
    }
    // Nothing more buffered.
    if (held != LumaPool::kNoSlot) break;
    if (exhausted) return Status::kPoolExhausted;
    const std::int64_t now = platform::now_ns();
    if (now >= deadline) {
      bump(counters_.timeouts);
      return Status::kTimeout;
    }
    pollfd p{.fd = fd_, .events = POLLIN, .revents = 0};
    if (::poll(&p, 1, static_cast<int>((deadline - now + kNsPerMs - 1) / kNsPerMs)) < 0 &&
        errno == EINTR) {
      bump(counters_.interrupted);
    }
  }
  out = newest;
  bump(counters_.frames);
  return Status::kFrame;
}

}  // namespace fbpf::drivers::camera
