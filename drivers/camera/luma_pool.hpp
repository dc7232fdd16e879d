// A fixed pool of luma frames for the camera: N slots of one size, allocated once at start;
// ownership passes by slot index (the capture thread acquires and fills a slot, whichever thread
// holds the frame releases it). Stands in for core/rt's frame pool until that is on main.
// Thread context: acquire() from one thread (the capture thread); release() from any thread.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace fbpf::drivers::camera {

class LumaPool {
 public:
  static constexpr std::uint32_t kNoSlot = UINT32_MAX;

  LumaPool() = default;
  // Allocates `slots` frames of `slot_bytes` each, 64-byte aligned. Not while frames are held.
  void reset(std::uint32_t slots, std::size_t slot_bytes);

  // A free slot, now owned by the caller, or kNoSlot when every slot is held.
  [[nodiscard]] std::uint32_t acquire() noexcept;
  void release(std::uint32_t slot) noexcept;

  [[nodiscard]] std::uint8_t* data(std::uint32_t slot) noexcept {
    return storage_.get() + static_cast<std::size_t>(slot) * slot_bytes_;
  }
  [[nodiscard]] std::uint32_t slots() const noexcept { return slots_; }
  [[nodiscard]] std::size_t slot_bytes() const noexcept { return slot_bytes_; }
  [[nodiscard]] std::uint32_t held() const noexcept;

 private:
  struct FreeDeleter {
    void operator()(std::uint8_t* p) const noexcept;
  };
  std::unique_ptr<std::uint8_t[], FreeDeleter> storage_;
  std::unique_ptr<std::atomic<bool>[]> held_;
  std::uint32_t slots_ = 0;
  std::size_t slot_bytes_ = 0;
  std::uint32_t next_ = 0;  // round-robin start of the search (capture thread only)
};

}  // namespace fbpf::drivers::camera
