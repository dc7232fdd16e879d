// A clock handed to core code: core reads no clock itself (docs/style.md §1), so a component that
// measures its own stages (the tracker's stage times, the simulated trial's costs) calls the
// function it was given. A function pointer and a context, not std::function: no allocation, and
// the call is cheap enough for the vision thread.
// Thread context: the source is called on the thread of the component it was given to.
#pragma once

#include <cstdint>

namespace fbpf::core {

struct ClockSource {
  // Nanoseconds of the caller's clock (CLOCK_MONOTONIC, or a thread's CPU time for costs); null:
  // no clock.
  std::int64_t (*now_ns)(void* context) = nullptr;
  void* context = nullptr;
  // now_ns(context), or 0 without a clock (every duration measured is then 0).
  [[nodiscard]] std::int64_t now() const { return now_ns ? now_ns(context) : 0; }
};

}  // namespace fbpf::core
