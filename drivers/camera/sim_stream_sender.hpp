// The simulator's side of sim:// (drivers/camera/sim_stream.hpp): listens on a UNIX socket
// path, accepts cameras as they connect (up to kMaxClients), announces the stream's format to
// each, and sends every frame to all of them. A client that hangs up or stops reading for longer
// than `stall_timeout_ms` is dropped; the sender never fails because of a client.
//
// Pacing is the caller's: the simulator calls send() at its own (simulated) rate, or as fast as
// it renders. With `drop_when_busy` a frame is skipped for a client whose socket buffer is still
// full (a live stream); without it send() waits for the client (lockstep).
// Thread context: thread-bound (the simulator's camera thread). No allocation after listen().
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>

#include "core/common/expected.hpp"
#include "drivers/camera/camera.hpp"

namespace fbpf::drivers::camera {

struct SimSenderOptions {
  int width_px = 720;
  int height_px = 480;
  Field field = Field::kProgressive;
  bool drop_when_busy = false;
  int stall_timeout_ms = 1000;
};

struct SimSendResult {
  int delivered = 0;        // clients that got the frame
  int skipped = 0;          // clients busy (drop_when_busy) that did not
  int dropped_clients = 0;  // clients disconnected during this send
};

class SimFrameSender {
 public:
  static constexpr int kMaxClients = 4;

  // Binds and listens on `socket_path`, created with mode kSocketMode (owner and group may
  // connect). A stale socket file there is replaced; anything else there (a regular file, a
  // directory, a link) is an error and left alone.
  static constexpr unsigned kSocketMode = 0660;
  static Expected<std::unique_ptr<SimFrameSender>> listen(const std::filesystem::path& socket_path,
                                                          const SimSenderOptions& options);
  ~SimFrameSender();
  SimFrameSender(const SimFrameSender&) = delete;
  SimFrameSender& operator=(const SimFrameSender&) = delete;

  // Accepts clients that are waiting; returns the number connected.
  int accept_pending() noexcept;
  // Waits up to `timeout_ms` for at least one client.
  bool wait_for_client(int timeout_ms) noexcept;

  // Sends one frame of the announced size: `height_px` rows of `width_px` bytes, `stride_bytes`
  // apart. `t_ns` is the frame's time on the simulator's clock; `sequence` its number.
  SimSendResult send(const std::uint8_t* luma, int stride_bytes, std::int64_t t_ns,
                     std::uint64_t sequence) noexcept;

  [[nodiscard]] int clients() const noexcept;
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }

 private:
  SimFrameSender(std::filesystem::path path, int listen_fd, const SimSenderOptions& options);
  // The socket file this sender made (its device and inode): the destructor removes the path
  // only while it still names that file.
  std::uint64_t socket_dev_ = 0;
  std::uint64_t socket_ino_ = 0;
  bool send_all(int fd, const void* data, std::size_t size) noexcept;
  bool send_frame(int fd, const std::uint8_t* header, const std::uint8_t* luma,
                  int stride_bytes) noexcept;
  void drop(int index) noexcept;

  std::filesystem::path path_;
  int listen_fd_ = -1;
  SimSenderOptions options_;
  std::array<int, kMaxClients> clients_{};
};

}  // namespace fbpf::drivers::camera
