// FramePool: N frames of a configured size, allocated once, passed between one producer (the
// capture thread) and one consumer (the vision thread) by handle, with the newest-frame policy:
// a slow consumer always gets the latest frame and the older ones go back to the pool, counted as
// dropped (docs/design.md §1, docs/realtime.md §8 "low latency").
//
// How: the producer fills a frame it acquired and publishes it into a one-slot mailbox by atomic
// exchange; if the mailbox still held an older frame the consumer never took, that frame comes
// back to the producer at once (dropped). The consumer takes the mailbox's frame by exchange and
// gives it back, when its handle goes away, through an SpscRing to the producer. No call
// allocates, locks or throws; only take_newest_wait() blocks (a futex wait, the consumer's own
// wait), and publish() makes a futex wake only when a consumer is waiting.
//
// With one frame being filled, one in the mailbox and one held by the consumer the producer never
// starves, so 3 frames is the useful minimum; give one more per extra frame the consumer keeps.
//
// Thread context: acquire() and publish() on the producer thread; take_newest*() on the consumer
// thread; a FrameHandle is bound to the side that obtained it (destroying it gives the frame back
// on that side, so only that thread may destroy or reset it); stats() and the sizes from any
// thread.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/common/expected.hpp"
#include "core/rt/cache_line.hpp"
#include "core/rt/counter.hpp"
#include "core/rt/spsc_ring.hpp"

namespace fbpf::core::rt {

// What the producer says about a frame; the pool never interprets it.
struct FrameMeta {
  std::int64_t stamp_ns = 0;     // when the image was taken (e.g. the V4L2 buffer timestamp)
  std::int64_t received_ns = 0;  // when the producer got it (CLOCK_MONOTONIC)
  std::uint64_t sequence = 0;    // the source's frame counter (gaps mean the source dropped)
  std::int32_t width_px = 0;
  std::int32_t height_px = 0;
  std::int32_t stride_bytes = 0;  // bytes from one row to the next
  std::uint32_t fourcc = 0;       // pixel format code, 0 when unknown
  std::size_t size_bytes = 0;     // bytes of data() in use (<= frame_bytes())
};

struct FramePoolStats {
  std::uint64_t published = 0;  // frames the producer published
  std::uint64_t taken = 0;      // frames the consumer took
  std::uint64_t dropped = 0;    // published, then replaced by a newer one before being taken
  std::uint64_t starved = 0;    // acquire() calls that found every frame in use
};

class FramePool;

// Owns one frame of a FramePool until it is published, reset or destroyed. Move-only.
class FrameHandle {
 public:
  FrameHandle() = default;
  FrameHandle(FrameHandle&& other) noexcept;
  FrameHandle& operator=(FrameHandle&& other) noexcept;
  FrameHandle(const FrameHandle&) = delete;
  FrameHandle& operator=(const FrameHandle&) = delete;
  ~FrameHandle() { reset(); }

  [[nodiscard]] explicit operator bool() const noexcept { return pool_ != nullptr; }
  // Which of the pool's frames (0 .. frame_count-1); only for a non-empty handle.
  [[nodiscard]] std::uint32_t index() const noexcept { return index_; }
  // The frame's bytes (frame_bytes() of them, 64-byte aligned) and its metadata.
  [[nodiscard]] std::span<std::byte> data() noexcept;
  [[nodiscard]] std::span<const std::byte> data() const noexcept;
  [[nodiscard]] FrameMeta& meta() noexcept;
  [[nodiscard]] const FrameMeta& meta() const noexcept;

  // Gives the frame back to the pool now (on the side that obtained it); then empty.
  void reset() noexcept;

 private:
  friend class FramePool;
  enum class Side : std::uint8_t { kProducer, kConsumer };
  FrameHandle(FramePool* pool, std::uint32_t index, Side side) noexcept
      : pool_(pool), index_(index), side_(side) {}

  FramePool* pool_ = nullptr;
  std::uint32_t index_ = 0;
  Side side_ = Side::kProducer;
};

class FramePool {
 public:
  // frame_count >= 2 frames of frame_bytes >= 1 bytes each, zeroed (so their pages are
  // faulted in). Allocates: call at start-up.
  static Expected<std::unique_ptr<FramePool>> create(std::size_t frame_count,
                                                     std::size_t frame_bytes);

  FramePool(const FramePool&) = delete;
  FramePool& operator=(const FramePool&) = delete;
  ~FramePool();

  // Producer: a free frame to fill, or an empty handle when all frames are held (counted in
  // `starved`; the producer then skips this frame).
  FrameHandle acquire() noexcept;
  // Producer: makes `frame` (from acquire(), with its meta filled in) the newest frame. An older
  // frame still waiting in the mailbox goes back to the pool and counts as dropped.
  void publish(FrameHandle&& frame) noexcept;

  // Consumer: the newest published frame not yet taken, or an empty handle.
  FrameHandle take_newest() noexcept;
  // Consumer: as take_newest(), but waits up to timeout_ns for a publication when none is
  // waiting. An empty handle means the time ran out (or a spurious wake-up). Blocks: not for
  // a thread that must not sleep.
  FrameHandle take_newest_wait(std::int64_t timeout_ns) noexcept;

  [[nodiscard]] FramePoolStats stats() const noexcept;
  [[nodiscard]] std::size_t frame_count() const noexcept { return meta_.size(); }
  [[nodiscard]] std::size_t frame_bytes() const noexcept { return frame_bytes_; }

 private:
  friend class FrameHandle;
  static constexpr std::uint32_t kNoFrame = 0xFFFFFFFFU;

  FramePool(std::size_t frame_count, std::size_t frame_bytes);
  void give_back(std::uint32_t index, FrameHandle::Side side) noexcept;
  [[nodiscard]] std::byte* frame_data(std::uint32_t index) const noexcept {
    return base_ + static_cast<std::size_t>(index) * frame_stride_bytes_;
  }

  const std::size_t frame_bytes_;
  const std::size_t frame_stride_bytes_;  // frame_bytes_ rounded up to a cache line
  std::unique_ptr<std::byte[]> storage_;
  std::byte* base_ = nullptr;  // storage_ aligned to a cache line
  std::vector<FrameMeta> meta_;

  // Producer-owned: frames it may fill, as a stack.
  std::vector<std::uint32_t> spare_;
  std::size_t spare_count_ = 0;
  // Consumer -> producer: frames the consumer is done with.
  SpscRing<std::uint32_t> returned_;

  // The newest published frame, or kNoFrame; exchanged by both sides.
  alignas(kCacheLineBytes) std::atomic<std::uint32_t> mailbox_{kNoFrame};
  // Bumped on every publish (futex word for take_newest_wait); consumers waiting.
  alignas(kCacheLineBytes) std::atomic<std::uint32_t> publish_count_{0};
  std::atomic<std::uint32_t> waiters_{0};

  // Producer-written counters, then the consumer's.
  alignas(kCacheLineBytes) Counter published_;
  Counter dropped_;
  Counter starved_;
  alignas(kCacheLineBytes) Counter taken_;
};

}  // namespace fbpf::core::rt
