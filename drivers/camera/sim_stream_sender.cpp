#include "drivers/camera/sim_stream_sender.hpp"

#include <cerrno>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <linux/sockios.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "drivers/camera/sim_stream.hpp"

namespace fbpf::drivers::camera {

namespace {

Expected<sockaddr_un> unix_address(const std::filesystem::path& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string s = path.string();
  if (s.empty() || s.size() >= sizeof addr.sun_path) {
    return make_error("sim socket path \"" + s + "\": empty or longer than " +
                      std::to_string(sizeof addr.sun_path - 1) + " bytes");
  }
  std::memcpy(addr.sun_path, s.c_str(), s.size() + 1);
  return addr;
}

}  // namespace

Expected<std::unique_ptr<SimFrameSender>> SimFrameSender::listen(
    const std::filesystem::path& socket_path, const SimSenderOptions& options) {
  if (options.width_px < 1 || options.height_px < 1 || options.width_px > sim_stream::kMaxSidePx ||
      options.height_px > sim_stream::kMaxSidePx) {
    return make_error("sim sender: frame size out of 1..4096");
  }
  auto addr = unix_address(socket_path);
  if (!addr) return Unexpected(addr.error());
  struct stat existing {};
  if (::lstat(socket_path.c_str(), &existing) == 0) {
    if (!S_ISSOCK(existing.st_mode)) {
      return make_error("sim sender: " + socket_path.string() +
                        " exists and is not a socket; not replacing it");
    }
    ::unlink(socket_path.c_str());  // a stale socket of an earlier run
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return make_error(std::string("sim sender: socket: ") + std::strerror(errno));
  // The mode is set between bind and listen: nobody can connect before listen(), so the
  // process's umask never decides who may (and the umask, process-wide, is left alone).
  struct stat made {};
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) < 0 ||
      ::chmod(socket_path.c_str(), kSocketMode) < 0 || ::lstat(socket_path.c_str(), &made) < 0 ||
      ::listen(fd, kMaxClients) < 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    return make_error("sim sender: " + socket_path.string() + ": " + why);
  }
  std::unique_ptr<SimFrameSender> sender(new SimFrameSender(socket_path, fd, options));
  sender->socket_dev_ = made.st_dev;
  sender->socket_ino_ = made.st_ino;
  return sender;
}

SimFrameSender::SimFrameSender(std::filesystem::path path, int listen_fd,
                               const SimSenderOptions& options)
    : path_(std::move(path)), listen_fd_(listen_fd), options_(options) {
  clients_.fill(-1);
}

SimFrameSender::~SimFrameSender() {
  for (int i = 0; i < kMaxClients; ++i)
    drop(i);
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    struct stat now {};
    if (::lstat(path_.c_str(), &now) == 0 && S_ISSOCK(now.st_mode) && now.st_dev == socket_dev_ &&
        now.st_ino == socket_ino_) {
      ::unlink(path_.c_str());
    }
  }
}

void SimFrameSender::drop(int index) noexcept {
  if (clients_[static_cast<std::size_t>(index)] >= 0) {
    ::close(clients_[static_cast<std::size_t>(index)]);
    clients_[static_cast<std::size_t>(index)] = -1;
  }
}

int SimFrameSender::clients() const noexcept {
  int n = 0;
  for (int fd : clients_)
    n += fd >= 0 ? 1 : 0;
  return n;
}

bool SimFrameSender::send_all(int fd, const void* data, std::size_t size) noexcept {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = ::send(fd, p, size, MSG_NOSIGNAL);
    if (n > 0) {
      p += n;
      size -= static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd pfd{.fd = fd, .events = POLLOUT, .revents = 0};
      int r = 0;
      do {
        r = ::poll(&pfd, 1, options_.stall_timeout_ms);
      } while (r < 0 && errno == EINTR);
      if (r <= 0 || (pfd.revents & (POLLERR | POLLHUP)) != 0) return false;
      continue;
    }
    return false;
  }
  return true;
}

bool SimFrameSender::send_frame(int fd, const std::uint8_t* header, const std::uint8_t* luma,
                                int stride_bytes) noexcept {
  if (!send_all(fd, header, sim_stream::kHeaderBytes)) return false;
  // The wire carries rows of exactly width bytes (stride on the wire = width).
  const auto width = static_cast<std::size_t>(options_.width_px);
  if (stride_bytes == options_.width_px) {
    return send_all(fd, luma, width * static_cast<std::size_t>(options_.height_px));
  }
  for (int y = 0; y < options_.height_px; ++y) {
    if (!send_all(fd, luma + static_cast<std::ptrdiff_t>(y) * stride_bytes, width)) return false;
  }
  return true;
}

int SimFrameSender::accept_pending() noexcept {
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR) continue;
      break;  // EAGAIN: nobody waiting (other errors: try again next time)
    }
    int slot = -1;
    for (int i = 0; i < kMaxClients; ++i) {
      if (clients_[static_cast<std::size_t>(i)] < 0) {
        slot = i;
        break;
      }
    }
    const sim_stream::Header announce{.kind = sim_stream::Kind::kFormat,
                                      .width_px = options_.width_px,
                                      .height_px = options_.height_px,
                                      .stride_bytes = options_.width_px,
                                      .field = options_.field};
    std::uint8_t header[sim_stream::kHeaderBytes];
    sim_stream::encode(announce, header);
    if (slot < 0 || !send_all(fd, header, sizeof header)) {
      ::close(fd);
      continue;
    }
    clients_[static_cast<std::size_t>(slot)] = fd;
  }
  return clients();
}

bool SimFrameSender::wait_for_client(int timeout_ms) noexcept {
  if (accept_pending() > 0) return true;
  pollfd pfd{.fd = listen_fd_, .events = POLLIN, .revents = 0};
  int r = 0;
  do {
    r = ::poll(&pfd, 1, timeout_ms);
  } while (r < 0 && errno == EINTR);
  return accept_pending() > 0;
}

SimSendResult SimFrameSender::send(const std::uint8_t* luma, int stride_bytes, std::int64_t t_ns,
                                   std::uint64_t sequence) noexcept {
  SimSendResult result;
  accept_pending();
  const sim_stream::Header h{
      .kind = sim_stream::Kind::kFrame,
      .width_px = options_.width_px,
      .height_px = options_.height_px,
      .stride_bytes = options_.width_px,
      .field = options_.field,
      .t_ns = t_ns,
      .sequence = sequence,
      .payload_bytes = static_cast<std::uint32_t>(options_.width_px * options_.height_px)};
  std::uint8_t header[sim_stream::kHeaderBytes];
  sim_stream::encode(h, header);
  const std::size_t frame_bytes = sim_stream::kHeaderBytes + h.payload_bytes;
  for (int i = 0; i < kMaxClients; ++i) {
    const int fd = clients_[static_cast<std::size_t>(i)];
    if (fd < 0) continue;
    if (options_.drop_when_busy) {
      // Room for the whole frame in the socket buffer, or skip it for this client.
      int queued = 0;
      int capacity = 0;
      socklen_t len = sizeof capacity;
      if (::ioctl(fd, SIOCOUTQ, &queued) == 0 &&
          ::getsockopt(fd, SOL_SOCKET, SO_SNDBUF, &capacity, &len) == 0 && queued > 0 &&
          static_cast<std::size_t>(capacity - queued) < frame_bytes) {
        ++result.skipped;
        continue;
      }
    }
    if (send_frame(fd, header, luma, stride_bytes)) {
      ++result.delivered;
    } else {
      drop(i);
      ++result.dropped_clients;
    }
  }
  return result;
}

}  // namespace fbpf::drivers::camera
