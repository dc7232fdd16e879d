#include "drivers/camera/luma_pool.hpp"

#include <cstdlib>
#include <cstring>
#include <new>

namespace fbpf::drivers::camera {

namespace {
constexpr std::size_t kAlignBytes = 64;
}

void LumaPool::FreeDeleter::operator()(std::uint8_t* p) const noexcept {
  std::free(p);
}

void LumaPool::reset(std::uint32_t slots, std::size_t slot_bytes) {
  slot_bytes_ = (slot_bytes + kAlignBytes - 1) / kAlignBytes * kAlignBytes;
  slots_ = slots;
  const std::size_t total = static_cast<std::size_t>(slots) * slot_bytes_;
  storage_.reset(static_cast<std::uint8_t*>(std::aligned_alloc(kAlignBytes, total ? total : 64)));
  if (!storage_) {
    throw std::bad_alloc();
  }
  std::memset(storage_.get(), 0, total);  // touch every page now, not on the capture path
  held_ = std::make_unique<std::atomic<bool>[]>(slots);
  for (std::uint32_t i = 0; i < slots; ++i) {
    held_[i].store(false, std::memory_order_relaxed);
  }
  next_ = 0;
}

std::uint32_t LumaPool::acquire() noexcept {
  for (std::uint32_t n = 0; n < slots_; ++n) {
    const std::uint32_t slot = (next_ + n) % slots_;
    // Acquire pairs with release(): the consumer's reads of the slot happen before we refill it.
    if (!held_[slot].load(std::memory_order_acquire)) {
      held_[slot].store(true, std::memory_order_relaxed);  // only this thread sets it
      next_ = (slot + 1) % slots_;
      return slot;
    }
  }
  return kNoSlot;
}

void LumaPool::release(std::uint32_t slot) noexcept {
  if (slot < slots_) {
    held_[slot].store(false, std::memory_order_release);
  }
}

std::uint32_t LumaPool::held() const noexcept {
  std::uint32_t n = 0;
  for (std::uint32_t i = 0; i < slots_; ++i) {
    n += held_[i].load(std::memory_order_relaxed) ? 1U : 0U;
  }
  return n;
}

}  // namespace fbpf::drivers::camera
