#include "drivers/camera/luma_pool.hpp"

#include <new>
#include <stdexcept>
#include <utility>

namespace fbpf::drivers::camera {

void LumaPool::reset(std::uint32_t slots, std::size_t slot_bytes) {
  held_.clear();
  pool_.reset();
  auto pool = core::rt::FramePool::create(slots, slot_bytes);
  if (!pool) {
    throw std::runtime_error("camera frame pool: " + pool.error().message);
  }
  pool_ = std::move(*pool);
  held_.resize(slots);
}

std::uint32_t LumaPool::acquire() noexcept {
  if (!pool_) return kNoSlot;
  core::rt::FrameHandle frame = pool_->acquire();
  if (!frame) return kNoSlot;
  const std::uint32_t slot = frame.index();
  held_[slot] = std::move(frame);
  return slot;
}

void LumaPool::release(std::uint32_t slot) noexcept {
  if (slot < held_.size()) held_[slot].reset();
}

void LumaPool::publish(std::uint32_t slot, const core::rt::FrameMeta& meta) noexcept {
  if (!held(slot)) return;
  held_[slot].meta() = meta;
  pool_->publish(std::move(held_[slot]));
}

std::uint32_t LumaPool::held_count() const noexcept {
  std::uint32_t n = 0;
  for (const auto& h : held_)
    n += h ? 1U : 0U;
  return n;
}

}  // namespace fbpf::drivers::camera
