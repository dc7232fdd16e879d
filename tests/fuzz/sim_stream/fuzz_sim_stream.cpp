// libFuzzer target: the bytes a sim:// peer sends (drivers/camera/sim_stream.hpp), read by a real
// SimCamera over a real UNIX socket. The input is the whole stream: the format announcement, then
// frame headers and payloads, then the peer hangs up. Whatever it holds, start() gives a frame
// size or an error, and next() delivers frames of that size (their rows inside the slot; ASan
// watches the payload reads, the bug of issue 18) until the stream ends as a lost device.
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "drivers/camera/sim_camera.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using fbpf::fuzz::check;

namespace {

namespace camera = fbpf::drivers::camera;

// Inputs longer than this are cut: the writer then never blocks on the socket buffer.
constexpr std::size_t kMaxStreamBytes = 64 * 1024;
constexpr int kMaxNextCalls = 64;

// One listening socket for the whole run.
struct Listener {
  std::string path = "/tmp/fbpf-fuzz-sim-" + std::to_string(::getpid()) + ".sock";
  int fd = -1;
  Listener() {
    fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    check(path.size() < sizeof addr.sun_path);
    path.copy(addr.sun_path, path.size());
    ::unlink(path.c_str());
    check(fd >= 0 && ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0 &&
          ::listen(fd, 4) == 0);
  }
  ~Listener() {
    ::close(fd);
    ::unlink(path.c_str());
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Listener listener;
  if (size > kMaxStreamBytes) size = kMaxStreamBytes;
  // The peer: accepts the camera, sends the input, hangs up.
  std::thread peer([&] {
    const int c = ::accept(listener.fd, nullptr, nullptr);
    if (c < 0) return;
    std::size_t sent = 0;
    while (sent < size) {
      const ssize_t n = ::send(c, data + sent, size - sent, MSG_NOSIGNAL);
      if (n <= 0) break;
      sent += static_cast<std::size_t>(n);
    }
    ::close(c);
  });
  camera::Options options;
  options.reopen_min_ms = 60'000;  // no reconnect within one input
  options.reopen_max_ms = 60'000;
  camera::SimCamera cam(listener.path, options);
  const auto started = cam.start();
  peer.join();
  if (!started) {
    check(!started.error().message.empty());
    return 0;
  }
  const int width = cam.format().width_px;
  const int height = cam.format().height_px;
  check(width >= 1 && width <= 4096 && height >= 1 && height <= 4096);
  for (int i = 0; i < kMaxNextCalls; ++i) {
    camera::FrameView frame;
    const camera::Status status = cam.next(frame, 0);
    if (status != camera::Status::kFrame) break;
    check(frame.width_px == width && frame.height_px == height && frame.stride_bytes == width);
    // Touch every byte of the delivered frame (ASan: it lies inside the slot).
    unsigned sum = 0;
    for (int k = 0; k < width * height; ++k)
      sum += frame.luma[k];
    (void)sum;
    cam.release(frame);
  }
  cam.stop();
  return 0;
}
