// TraceScope: records a slice on a thread's TraceBuffer (core/rt/trace_buffer.hpp) from the
// clock, from construction to destruction. Thread context: the buffer's owner thread; no
// allocation, no lock.
#pragma once

#include <cstdint>

#include "core/rt/trace_buffer.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::platform {

// Records a slice from construction to destruction on `buffer` (nothing when buffer is null).
// Owner thread of the buffer; reads the clock twice.
class TraceScope {
 public:
  TraceScope(core::rt::TraceBuffer* buffer, const char* name, std::int64_t arg = 0) noexcept
      : buffer_(buffer), name_(name), arg_(arg), start_ns_(buffer != nullptr ? now_ns() : 0) {}
  TraceScope(const TraceScope&) = delete;
  TraceScope& operator=(const TraceScope&) = delete;
  ~TraceScope() {
    if (buffer_ != nullptr) {
      buffer_->slice(name_, start_ns_, now_ns(), arg_);
    }
  }
  // Changes the number the slice will carry (e.g. a result known only at the end).
  void set_arg(std::int64_t arg) noexcept { arg_ = arg; }

 private:
  core::rt::TraceBuffer* buffer_;
  const char* name_;
  std::int64_t arg_;
  std::int64_t start_ns_;
};

}  // namespace fbpf::drivers::platform
