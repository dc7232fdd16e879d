#include "core/rt/frame_pool.hpp"

#include <cassert>
#include <climits>
#include <cstdint>
#include <ctime>
#include <string>
#include <utility>

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "core/rt/timespec.hpp"

namespace fbpf::core::rt {
namespace {

std::size_t round_up_to_cache_line(std::size_t bytes) {
  return (bytes + kCacheLineBytes - 1) / kCacheLineBytes * kCacheLineBytes;
}

// The futex word is the 32-bit atomic itself (std::atomic<uint32_t> is lock-free and has the
// layout of uint32_t on Linux).
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t expected, std::int64_t timeout_ns) {
  const timespec timeout = to_timespec(timeout_ns);  // FUTEX_WAIT's timeout is relative
  // EAGAIN (the word changed), EINTR and ETIMEDOUT all just return: the caller looks again.
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT_PRIVATE, expected,
          &timeout, nullptr, 0);
}

void futex_wake_all(std::atomic<std::uint32_t>& word) {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr,
          nullptr, 0);
}

}  // namespace

FrameHandle::FrameHandle(FrameHandle&& other) noexcept
    : pool_(std::exchange(other.pool_, nullptr)), index_(other.index_), side_(other.side_) {}

FrameHandle& FrameHandle::operator=(FrameHandle&& other) noexcept {
  if (this != &other) {
    reset();
    pool_ = std::exchange(other.pool_, nullptr);
    index_ = other.index_;
    side_ = other.side_;
  }
  return *this;
}

std::span<std::byte> FrameHandle::data() noexcept {
  assert(pool_ != nullptr);
  return {pool_->frame_data(index_), pool_->frame_bytes_};
}

std::span<const std::byte> FrameHandle::data() const noexcept {
  assert(pool_ != nullptr);
  return {pool_->frame_data(index_), pool_->frame_bytes_};
}

FrameMeta& FrameHandle::meta() noexcept {
  assert(pool_ != nullptr);
  return pool_->meta_[index_];
}

const FrameMeta& FrameHandle::meta() const noexcept {
  assert(pool_ != nullptr);
  return pool_->meta_[index_];
}

void FrameHandle::reset() noexcept {
  if (pool_ != nullptr) {
    std::exchange(pool_, nullptr)->give_back(index_, side_);
  }
}

Expected<std::unique_ptr<FramePool>> FramePool::create(std::size_t frame_count,
                                                       std::size_t frame_bytes) {
  if (frame_count < 2 || frame_count >= kNoFrame) {
    return make_error("frame pool needs at least 2 frames, got " + std::to_string(frame_count),
                      "frame_count");
  }
  if (frame_bytes == 0) {
    return make_error("frame pool frames must hold at least 1 byte", "frame_bytes");
  }
  return std::unique_ptr<FramePool>(new FramePool(frame_count, frame_bytes));
}

FramePool::FramePool(std::size_t frame_count, std::size_t frame_bytes)
    : frame_bytes_(frame_bytes),
      frame_stride_bytes_(round_up_to_cache_line(frame_bytes)),
      // One extra cache line so that the first frame can start on a line boundary; zeroed, so
      // every page is touched now rather than on the first capture.
      storage_(std::make_unique<std::byte[]>(frame_count * frame_stride_bytes_ + kCacheLineBytes)),
      meta_(frame_count),
      spare_(frame_count),
      spare_count_(frame_count),
      returned_(frame_count) {
  const auto address = reinterpret_cast<std::uintptr_t>(storage_.get());
  const std::size_t misalignment = address % kCacheLineBytes;
  base_ = storage_.get() + (misalignment == 0 ? 0 : kCacheLineBytes - misalignment);
  for (std::size_t i = 0; i < frame_count; ++i) {
    // Frame 0 on top of the stack, so the first acquire() gets frame 0.
    spare_[i] = static_cast<std::uint32_t>(frame_count - 1 - i);
  }
}

FramePool::~FramePool() = default;

FrameHandle FramePool::acquire() noexcept {
  if (spare_count_ == 0) {
    std::uint32_t index = kNoFrame;
    if (!returned_.try_pop(index)) {
      starved_.add();
      return {};
    }
    return {this, index, FrameHandle::Side::kProducer};
  }
  --spare_count_;
  return {this, spare_[spare_count_], FrameHandle::Side::kProducer};
}

void FramePool::publish(FrameHandle&& frame) noexcept {
  assert(frame.pool_ == this && frame.side_ == FrameHandle::Side::kProducer);
  const std::uint32_t index = frame.index_;
  frame.pool_ = nullptr;  // ownership moves into the mailbox
  // Release: the frame's bytes and meta written before are visible to the consumer's acquire in
  // take_newest(). A frame we get back was last written by this thread and never taken, so it is
  // ours again at once; acquire keeps that hand-back as strong as the consumer's.
  const std::uint32_t older = mailbox_.exchange(index, std::memory_order_acq_rel);
  published_.add();
  if (older != kNoFrame) {
    dropped_.add();
    spare_[spare_count_++] = older;
  }
  // Sequentially consistent pair with take_newest_wait(): either this thread sees the waiter
  // and wakes it, or the waiter's futex sees the new count and does not sleep.
  publish_count_.fetch_add(1, std::memory_order_seq_cst);
  if (waiters_.load(std::memory_order_seq_cst) != 0) {
    futex_wake_all(publish_count_);
  }
}

FrameHandle FramePool::take_newest() noexcept {
  // Acquire pairs with publish()'s release: the frame's contents are complete.
  const std::uint32_t index = mailbox_.exchange(kNoFrame, std::memory_order_acquire);
  if (index == kNoFrame) {
    return {};
  }
  taken_.add();
  return {this, index, FrameHandle::Side::kConsumer};
}

FrameHandle FramePool::take_newest_wait(std::int64_t timeout_ns) noexcept {
  const std::uint32_t seen = publish_count_.load(std::memory_order_seq_cst);
  if (FrameHandle frame = take_newest()) {
    return frame;
  }
  if (timeout_ns > 0) {
    waiters_.fetch_add(1, std::memory_order_seq_cst);
    futex_wait(publish_count_, seen, timeout_ns);
    waiters_.fetch_sub(1, std::memory_order_relaxed);
  }
  return take_newest();
}

FramePoolStats FramePool::stats() const noexcept {
  // Independent counters: each is exact, the set is a snapshot taken a few loads apart.
  return {published_.load(), taken_.load(), dropped_.load(), starved_.load()};
}

void FramePool::give_back(std::uint32_t index, FrameHandle::Side side) noexcept {
  if (side == FrameHandle::Side::kProducer) {
    spare_[spare_count_++] = index;
    return;
  }
  // Capacity is frame_count, so the ring always has room for a frame the consumer held.
  const bool pushed = returned_.try_push(index);
  assert(pushed && "frame pool return ring full: a frame was given back twice");
  static_cast<void>(pushed);
}

}  // namespace fbpf::core::rt
