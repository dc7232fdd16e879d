#include "drivers/camera/capture_thread.hpp"

#include <utility>

namespace fbpf::drivers::camera {

Expected<std::unique_ptr<CaptureThread>> CaptureThread::start(Camera& camera,
                                                              CaptureOptions options) {
  std::unique_ptr<CaptureThread> self(new CaptureThread(camera, options.timeout_ns));
  CaptureThread* loop = self.get();
  auto thread = platform::RtThread::start(std::move(options.thread),
                                          [loop](const std::stop_token& stop) { loop->run(stop); });
  if (!thread) {
    return Unexpected(thread.error());
  }
  self->thread_.emplace(std::move(*thread));
  return self;
}

void CaptureThread::stop() {
  if (thread_) {
    thread_->stop();
  }
}

void CaptureThread::run(const std::stop_token& stop) noexcept {
  while (!stop.stop_requested()) {
    FrameView frame;
    const Status status = camera_.next(frame, timeout_ns_);
    if (status == Status::kFrame) {
      camera_.publish(frame);
      // Frames again after a timeout or a lost device: the status says so (stored on change only).
      if (last_status_.load(std::memory_order_relaxed) != Status::kFrame) {
        last_status_.store(Status::kFrame, std::memory_order_relaxed);
      }
      continue;
    }
    camera_.publish_error();  // before the status that points at it
    last_status_.store(status, std::memory_order_relaxed);
    if (status == Status::kEndOfStream || status == Status::kError) {
      // Release: what the camera wrote (last_error, stats) is visible to whoever sees ended().
      ended_.store(true, std::memory_order_release);
      return;
    }
  }
}

}  // namespace fbpf::drivers::camera
