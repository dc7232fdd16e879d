// The camera's luma frames, kept in core/rt's FramePool (N frames of one size, allocated once,
// ownership by handle, newest-frame policy between the capture thread and its consumer). This
// adapter gives the backends slot indices: acquire() takes a pool frame for the capture thread,
// release() gives it back, publish() hands it to the pool's consumer (the vision thread), which
// takes the newest with FramePool::take_newest*().
// Thread context: every member on the capture thread (the pool's producer side); the FramePool's
// consumer functions on the consumer's thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/rt/frame_pool.hpp"

namespace fbpf::drivers::camera {

class LumaPool {
 public:
  static constexpr std::uint32_t kNoSlot = UINT32_MAX;

  LumaPool() = default;
  // Allocates `slots` frames of `slot_bytes` each (start-up only; no frame may be held).
  void reset(std::uint32_t slots, std::size_t slot_bytes);

  // A free frame, now the caller's, or kNoSlot when every frame is held.
  [[nodiscard]] std::uint32_t acquire() noexcept;
  void release(std::uint32_t slot) noexcept;
  // Makes the held frame `slot` the pool's newest for its consumer (the slot is no longer ours).
  void publish(std::uint32_t slot, const core::rt::FrameMeta& meta) noexcept;

  [[nodiscard]] std::uint8_t* data(std::uint32_t slot) noexcept {
    return reinterpret_cast<std::uint8_t*>(held_[slot].data().data());
  }
  [[nodiscard]] bool held(std::uint32_t slot) const noexcept {
    return slot < held_.size() && static_cast<bool>(held_[slot]);
  }
  [[nodiscard]] std::uint32_t held_count() const noexcept;
  [[nodiscard]] core::rt::FramePool* frames() noexcept { return pool_.get(); }

 private:
  std::unique_ptr<core::rt::FramePool> pool_;
  std::vector<core::rt::FrameHandle> held_;  // by frame index: the frames the camera holds
};

}  // namespace fbpf::drivers::camera
