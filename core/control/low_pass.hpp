// First-order low-pass filter, y += α·(x − y) with α = 1 − exp(−2π·f_c·dt): the exact
// discretisation of τ·ẏ = x − y, τ = 1/(2π·f_c), for a sample held over dt. dt comes from the
// samples' timestamps, so the filter's behaviour does not depend on the step rate.
// Thread context: thread-bound (owned by one controller).
#pragma once

#include <cmath>
#include <numbers>
#include <utility>

namespace fbpf::core::control {

// α for cutoff f_c (Hz) over dt (s); dt ≤ 0 gives 0 (no change), f_c ≤ 0 gives 1 (no filter).
[[nodiscard]] inline double low_pass_alpha(double cutoff_hz, double dt_s) {
  if (!(dt_s > 0.0)) {
    return 0.0;
  }
  if (!(cutoff_hz > 0.0)) {
    return 1.0;
  }
  return 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * dt_s);
}

template <class T>
class LowPass {
 public:
  explicit LowPass(double cutoff_hz, T initial)
      : cutoff_hz_(cutoff_hz), value_(std::move(initial)) {}

  // Starts over at `value` (the next update() blends from it).
  void reset(const T& value) {
    value_ = value;
    primed_ = true;
  }
  // Forgets the state: the next update() takes its input as is.
  void clear() { primed_ = false; }

  const T& update(const T& input, double dt_s) {
    if (!primed_) {
      reset(input);
      return value_;
    }
    value_ = value_ + low_pass_alpha(cutoff_hz_, dt_s) * (input - value_);
    return value_;
  }

  [[nodiscard]] const T& value() const { return value_; }
  [[nodiscard]] bool primed() const { return primed_; }
  [[nodiscard]] double cutoff_hz() const { return cutoff_hz_; }

 private:
  double cutoff_hz_;
  T value_;
  bool primed_ = false;
};

}  // namespace fbpf::core::control
