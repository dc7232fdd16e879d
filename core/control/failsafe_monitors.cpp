#include "core/control/failsafe_monitors.hpp"

#include <algorithm>

namespace fbpf::core::control {

namespace {

// A monitor's transition as its event: raised with `raised_reason`, cleared with
// `cleared_reason`.
inline void report(Transition t, Failsafe failsafe, Reason raised_reason, Reason cleared_reason,
                   std::int64_t t_ns, EventList& events) {
  if (t == Transition::kNone) {
    return;  // the common case: no event
  }
  if (t == Transition::kRaised) {
    events.push({.kind = EventKind::kFailsafeRaised,
                 .reason = raised_reason,
                 .failsafe = failsafe,
                 .t_ns = t_ns});
  } else if (t == Transition::kCleared) {
    events.push({.kind = EventKind::kFailsafeCleared,
                 .reason = cleared_reason,
                 .failsafe = failsafe,
                 .t_ns = t_ns});
  }
}

}  // namespace

Eigen::Vector3d clamp_to_fence(const GeofenceParams& g, const Eigen::Vector3d& p) {
  const double m = 2.0 * g.margin_m;
  return {std::clamp(p.x(), g.x_min_m + m, g.x_max_m - m),
          std::clamp(p.y(), g.y_min_m + m, g.y_max_m - m), std::min(p.z(), g.z_max_m - m)};
}

FailsafeMonitors::FailsafeMonitors(const FailsafeParams& failsafe, const GeofenceParams& geofence)
    : failsafe_(failsafe),
      geofence_(geofence),
      pose_(0, failsafe.pose_recover_ns),
      vision_(0, failsafe.vision_recover_ns),
      fence_(0, 0),
      low_run_(failsafe.localization) {}

void FailsafeMonitors::update(std::int64_t t_ns, const MonitorInputs& in, EventList& events) {
  const FailsafeParams& f = failsafe_;
  pose_fresh_ = in.has_pose && t_ns - in.pose_stamp_ns <= f.pose_stale_ns;
  report(pose_.update(t_ns, !pose_fresh_, pose_fresh_, true), Failsafe::kPoseStale,
         Reason::kPoseStale, Reason::kPoseRecovered, t_ns, events);

  vision_fresh_ = in.has_vision && t_ns - in.vision_stamp_ns <= f.vision_stale_ns;
  const auto inliers = static_cast<std::int64_t>(in.inlier_count);
  if (in.new_vision_frame) {
    low_run_.add(inliers);
  }
  const bool lost = vision_fresh_ && low_run_.lost();
  const bool good = vision_fresh_ && inliers >= f.recover_inliers;
  report(vision_.update(t_ns, !vision_fresh_ || lost, good), Failsafe::kVisionLost,
         vision_fresh_ ? Reason::kVisionInliersLow : Reason::kVisionStale, Reason::kNone, t_ns,
         events);

  if (geofence_.enabled && pose_fresh_) {
    const bool outside = !inside_fence(geofence_, in.position_m, 0.0);
    const bool well_inside = inside_fence(geofence_, in.position_m, geofence_.margin_m);
    report(fence_.update(t_ns, outside, well_inside), Failsafe::kGeofence, Reason::kGeofenceBreach,
           Reason::kNone, t_ns, events);
  }
}

}  // namespace fbpf::core::control
