// "Localization lost": one rule, read by the tracker (TrackResult::lost), the flight
// controller's vision failsafe (core/control) and the simulator's trial metrics (core/sim).
// ORB-SLAM's: a frame with fewer than `min_inliers` inliers is low; `frames` low frames in a
// row mean localization is lost, and one frame at or above `min_inliers` ends the run.
// config/fbpf.toml's [localization] table sets it, once, for all three.
// Thread context: plain data and a counter owned by one thread; no allocation.
#pragma once

#include <cstdint>

#include "core/common/expected.hpp"
#include "core/common/range_error.hpp"

namespace fbpf::core::vision {

struct LocalizationRule {
  int min_inliers = 30;  // a frame with fewer inliers is low, [0, 2000]
  int frames = 3;        // this many low frames in a row: lost, [1, 1000]
};

[[nodiscard]] inline Expected<void> validate(const LocalizationRule& rule) {
  if (auto ok = check_range("min_inliers", rule.min_inliers, {.min = 0.0, .max = 2000.0}); !ok) {
    return ok;
  }
  return check_range("frames", rule.frames, {.min = 1.0, .max = 1000.0});
}

// The rule's evaluator: counts consecutive low frames.
class LowInlierRun {
 public:
  explicit LowInlierRun(const LocalizationRule& rule = {}) : rule_(rule) {}

  // One frame with `inliers` inliers; returns lost() after it.
  bool add(std::int64_t inliers) {
    frames_ = inliers < rule_.min_inliers ? frames_ + 1 : 0;
    return lost();
  }
  // Starts counting afresh (a new navigation, a new track).
  void reset() { frames_ = 0; }

  // Low frames in a row, the latest included.
  [[nodiscard]] int frames() const { return frames_; }
  [[nodiscard]] bool lost() const { return frames_ >= rule_.frames; }
  [[nodiscard]] const LocalizationRule& rule() const { return rule_; }

 private:
  LocalizationRule rule_;
  int frames_ = 0;
};

}  // namespace fbpf::core::vision
