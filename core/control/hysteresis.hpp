// A failsafe condition with hysteresis: raised once "bad" has held for raise_ns (or at once
// when forced), cleared once "good" has held for clear_ns. Between the two bands (neither bad
// nor good) the state holds and both timers restart.
// Thread context: thread-bound (owned by one controller).
#pragma once

#include <cstdint>

namespace fbpf::core::control {

enum class Transition : std::uint8_t { kNone, kRaised, kCleared };

class Hysteresis {
 public:
  Hysteresis(std::int64_t raise_ns, std::int64_t clear_ns)
      : raise_ns_(raise_ns), clear_ns_(clear_ns) {}

  Transition update(std::int64_t t_ns, bool bad, bool good, bool force_raise = false) {
    if (!bad) {
      bad_since_valid_ = false;
    } else if (!bad_since_valid_) {
      bad_since_ns_ = t_ns;
      bad_since_valid_ = true;
    }
    if (!good) {
      good_since_valid_ = false;
    } else if (!good_since_valid_) {
      good_since_ns_ = t_ns;
      good_since_valid_ = true;
    }
    if (!active_ && bad && (force_raise || t_ns - bad_since_ns_ >= raise_ns_)) {
      active_ = true;
      return Transition::kRaised;
    }
    if (active_ && good && t_ns - good_since_ns_ >= clear_ns_) {
      active_ = false;
      return Transition::kCleared;
    }
    return Transition::kNone;
  }

  [[nodiscard]] bool active() const { return active_; }

 private:
  std::int64_t raise_ns_;
  std::int64_t clear_ns_;
  std::int64_t bad_since_ns_ = 0;
  std::int64_t good_since_ns_ = 0;
  bool bad_since_valid_ = false;
  bool good_since_valid_ = false;
  bool active_ = false;
};

}  // namespace fbpf::core::control
