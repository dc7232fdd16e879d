#include "core/control/failsafe_monitors.hpp"

#include <algorithm>

namespace fbpf::core::control {

namespace {

// A battery reading back at battery (a reading glitch, a new cell) or a link delivering again
// clears its failsafe after this long; a landing either started goes on.
constexpr std::int64_t kLinkRecoverNs = 200 * kNsPerMs;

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
      battery_(0, kLinkRecoverNs),
      link_(0, kLinkRecoverNs),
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

  // The firmware's own verdict (pm.state, debounced onboard), while the reading is recent.
  const bool battery_recent = in.has_battery && t_ns - in.battery_stamp_ns <= f.battery_stale_ns;
  const bool battery_low = f.battery_land && battery_recent &&
                           (in.pm_state == kPmLowPower || in.pm_state == kPmShutDown);
  report(battery_.update(t_ns, battery_low, battery_recent && !battery_low), Failsafe::kBatteryLow,
         Reason::kBatteryLow, Reason::kNone, t_ns, events);

  // Nothing delivered for link_lost while flying (a link that has delivered once).
  const bool link_silent = f.link_lost_ns > 0 && in.has_link && in.link_alive_ns != 0 &&
                           t_ns - in.link_alive_ns > f.link_lost_ns;
  report(link_.update(t_ns, link_silent && in.airborne, !link_silent), Failsafe::kLinkLost,
         Reason::kLinkLost, Reason::kLinkRecovered, t_ns, events);
}

}  // namespace fbpf::core::control
