// The sim:// backend: frames from the simulator process over its UNIX socket
// (drivers/camera/sim_stream.hpp), with the simulator's timestamps and sequence numbers. The
// stream is paced by the sender (the simulator's own rate, or as fast as it renders); next()
// drains whatever has arrived and keeps the newest frame. A malformed header is counted and the
// connection dropped (its framing is lost); a lost connection is reconnected with back-off.
// Thread context: see camera.hpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/camera/backoff.hpp"
#include "drivers/camera/camera.hpp"
#include "drivers/camera/options.hpp"
#include "drivers/camera/sim_stream.hpp"

namespace fbpf::drivers::camera {

class SimCamera final : public Camera {
 public:
  // How long start() and a reconnect wait for the sender's format announcement.
  static constexpr std::int64_t kAnnounceTimeoutNs = 2'000'000'000;

  SimCamera(std::string socket_path, const Options& options);
  ~SimCamera() override;

  Expected<void> start() override;
  Status next(FrameView& out, std::int64_t timeout_ns) noexcept override;
  void stop() noexcept override;

 private:
  enum class Read : std::uint8_t { kDone, kNothing, kClosed, kTimeout };
  bool connect_socket() noexcept;
  void close_socket() noexcept;
  void lose(const char* why) noexcept;
  Read read_exact(std::uint8_t* data, std::size_t size, std::int64_t deadline_ns,
                  bool may_be_empty) noexcept;
  // A frame's payload: `h.height_px` rows of `h.stride_bytes`, of which the first `h.width_px`
  // bytes go to `dst` (rows of width) and the rest is read past.
  Read read_payload(std::uint8_t* dst, const sim_stream::Header& h,
                    std::int64_t deadline_ns) noexcept;
  bool read_announcement(std::int64_t deadline_ns) noexcept;

  std::string path_;
  Options options_;
  std::vector<std::uint8_t> scratch_;  // payloads read past when the pool is exhausted
  std::vector<std::uint8_t> padding_;  // row padding (stride beyond width) read past
  Backoff backoff_;
  int fd_ = -1;
  bool started_ = false;
  bool lost_ = false;
  bool have_last_ = false;
  std::uint64_t last_sequence_ = 0;
};

}  // namespace fbpf::drivers::camera
