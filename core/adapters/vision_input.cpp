#include "core/adapters/vision_input.hpp"

namespace fbpf::core::adapters {

void VisionFrame::reserve(std::size_t features) {
  features_.reserve(features);
}

void VisionFrame::assign(const vision::TrackResult& result) {
  assigned_ = true;
  stamp_ns_ = result.stamp_ns;
  inliers_ = result.inlier_count > 0 ? static_cast<std::size_t>(result.inlier_count) : 0;
  features_.clear();
  for (const vision::TrackedFeature& f : result.features) {
    if (f.age_frames >= 1 && features_.size() < features_.capacity()) {
      features_.push_back({pf::Vec2(f.undistorted_px.x, f.undistorted_px.y), f.inlier});
    }
  }
}

control::VisionInput VisionFrame::input() const {
  control::VisionInput out;
  out.valid = assigned_;
  out.stamp_ns = stamp_ns_;
  out.features = features_;
  out.inlier_count = inliers_;
  return out;
}

}  // namespace fbpf::core::adapters
