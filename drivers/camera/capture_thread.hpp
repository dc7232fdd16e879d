// The capture thread (docs/design.md §1): a started Camera's next() -> publish() loop on an
// RtThread with the priority and CPU of [daemon.capture], falling back to SCHED_OTHER and saying
// so in its report. The consumer (the vision thread, or a tool) takes the newest frame with
// camera.frames()->take_newest_wait() and reads it through from_meta().
//
// While the thread runs it owns the camera's capture side (next, release, publish): the owner
// touches only frames() and stats(). The loop ends when stop() is asked for, at the end of a
// file or image sequence, or on Status::kError; timeouts and a lost device are counted by the
// camera and the loop goes on (next() reopens with back-off). After stop() the owner has the
// camera back (stop() it, read last_error()).
//
// Thread context: start() and stop() on the owner's thread (they allocate and join); the
// accessors from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "core/common/expected.hpp"
#include "core/common/units.hpp"
#include "drivers/camera/camera.hpp"
#include "drivers/platform/rt_thread.hpp"

namespace fbpf::drivers::camera {

struct CaptureOptions {
  platform::ThreadOptions thread{.name = "capture"};
  // The longest next() wait: how long stop() may take, and the camera watchdog's period.
  std::int64_t timeout_ns = core::kNsPerS;
};

class CaptureThread {
 public:
  // `camera` must be started and outlive the thread.
  [[nodiscard]] static Expected<std::unique_ptr<CaptureThread>> start(Camera& camera,
                                                                      CaptureOptions options = {});
  ~CaptureThread() = default;  // stops and joins (thread_)
  CaptureThread(const CaptureThread&) = delete;
  CaptureThread& operator=(const CaptureThread&) = delete;

  void stop();

  [[nodiscard]] const platform::ThreadReport& report() const { return thread_->report(); }
  // The last status next() gave: kFrame while frames arrive (and before the first call), else
  // the timeout, lost device or end that interrupted them, until frames come again.
  [[nodiscard]] Status last_status() const noexcept {
    return last_status_.load(std::memory_order_relaxed);
  }
  // True once the loop ended on its own (end of stream or kError); last_status() says which.
  [[nodiscard]] bool ended() const noexcept { return ended_.load(std::memory_order_acquire); }

 private:
  explicit CaptureThread(Camera& camera, std::int64_t timeout_ns)
      : camera_(camera), timeout_ns_(timeout_ns) {}
  void run(const std::stop_token& stop) noexcept;

  Camera& camera_;
  std::int64_t timeout_ns_;
  std::atomic<Status> last_status_{Status::kFrame};
  std::atomic<bool> ended_{false};
  std::optional<platform::RtThread> thread_;
};

}  // namespace fbpf::drivers::camera
