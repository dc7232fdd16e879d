// vision::TrackResult → the controller's VisionInput (core/control/flight_controller.hpp). The
// controller reads the paper's feature set: the features tracked into the frame (age ≥ 1), in
// undistorted pixels, with their inlier flags, and the frame's inlier count. A VisionFrame
// keeps its own copy, so a result can be held back (the vision latency) while the tracker
// moves on.
// Thread context: a VisionFrame is thread-bound; assign() does not allocate once reserve() was
// called with the tracker's capacity.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/control/flight_controller.hpp"
#include "core/fbpf/potential_field.hpp"
#include "core/vision/tracker.hpp"

namespace fbpf::core::adapters {

class VisionFrame {
 public:
  // Room for `features` features; assign() keeps at most that many.
  void reserve(std::size_t features);
  // Copies the controller's view of `result` (stamp, inliers, tracked features).
  void assign(const vision::TrackResult& result);
  // Valid once assigned; the span points into this frame.
  [[nodiscard]] control::VisionInput input() const;

  [[nodiscard]] std::int64_t stamp_ns() const { return stamp_ns_; }
  [[nodiscard]] const std::vector<pf::Feature>& features() const { return features_; }

 private:
  bool assigned_ = false;
  std::int64_t stamp_ns_ = 0;
  std::size_t inliers_ = 0;
  std::vector<pf::Feature> features_;
};

}  // namespace fbpf::core::adapters
