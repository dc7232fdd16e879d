// The flight controller's failsafe monitors: pose staleness, vision loss, the geofence, the
// battery and the radio link, each
// a Hysteresis that raises and clears with a reason, apart from the state machine that reacts
// to them. The geofence's geometry (inside, nearest point inside) lives here too: the state
// machine checks goals and picks the breach hover point with it.
// Thread context: thread-bound (owned by one controller); no allocation.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "core/control/flight_state.hpp"
#include "core/control/hysteresis.hpp"
#include "core/control/params.hpp"
#include "core/vision/localization.hpp"

namespace fbpf::core::control {

// True when `p` lies inside the fence shrunk by `shrink_m` on every side (and below its top).
// Inline, as are the accessors below: the controller asks them on every step.
[[nodiscard]] inline bool inside_fence(const GeofenceParams& fence, const Eigen::Vector3d& p,
                                       double shrink_m) {
  return p.x() >= fence.x_min_m + shrink_m && p.x() <= fence.x_max_m - shrink_m &&
         p.y() >= fence.y_min_m + shrink_m && p.y() <= fence.y_max_m - shrink_m &&
         p.z() <= fence.z_max_m - shrink_m;
}

// The point inside the fence nearest `p`, twice its margin in (holding it clears the breach).
[[nodiscard]] Eigen::Vector3d clamp_to_fence(const GeofenceParams& fence, const Eigen::Vector3d& p);

// What the monitors read each step: the latest accepted inputs.
struct MonitorInputs {
  bool has_pose = false;
  std::int64_t pose_stamp_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  bool has_vision = false;
  std::int64_t vision_stamp_ns = 0;
  bool new_vision_frame = false;  // a result was accepted this step: the loss rule counts it
  std::size_t inlier_count = 0;
  // The vehicle's own reports (VehicleInput, core/control/flight_controller.hpp).
  bool has_battery = false;
  std::int64_t battery_stamp_ns = 0;
  std::int8_t pm_state = 0;  // the firmware's PMStates
  bool has_link = false;
  std::int64_t link_alive_ns = 0;
  bool airborne = false;  // the link failsafe watches a flight only
};

// The firmware's PMStates (pm.h): pm.state's values.
inline constexpr std::int8_t kPmBattery = 0;
inline constexpr std::int8_t kPmCharging = 1;
inline constexpr std::int8_t kPmCharged = 2;
inline constexpr std::int8_t kPmLowPower = 3;
inline constexpr std::int8_t kPmShutDown = 4;

class FailsafeMonitors {
 public:
  FailsafeMonitors(const FailsafeParams& failsafe, const GeofenceParams& geofence);

  // Updates every monitor at t_ns; each raise or clear pushes its event (stamped t_ns).
  void update(std::int64_t t_ns, const MonitorInputs& in, EventList& events);

  // The pose (vision result) is younger than pose_stale (vision_stale) at the last update.
  [[nodiscard]] bool pose_fresh() const { return pose_fresh_; }
  [[nodiscard]] bool vision_fresh() const { return vision_fresh_; }
  [[nodiscard]] bool active(Failsafe failsafe) const {
    switch (failsafe) {
      case Failsafe::kPoseStale:
        return pose_.active();
      case Failsafe::kVisionLost:
        return vision_.active();
      case Failsafe::kGeofence:
        return fence_.active();
      case Failsafe::kBatteryLow:
        return battery_.active();
      case Failsafe::kLinkLost:
        return link_.active();
    }
    return false;
  }
  // failsafe_bit(...) of every active failsafe.
  [[nodiscard]] std::uint32_t bits() const {
    return (pose_.active() ? failsafe_bit(Failsafe::kPoseStale) : 0U) |
           (vision_.active() ? failsafe_bit(Failsafe::kVisionLost) : 0U) |
           (fence_.active() ? failsafe_bit(Failsafe::kGeofence) : 0U) |
           (battery_.active() ? failsafe_bit(Failsafe::kBatteryLow) : 0U) |
           (link_.active() ? failsafe_bit(Failsafe::kLinkLost) : 0U);
  }

 private:
  FailsafeParams failsafe_;
  GeofenceParams geofence_;
  Hysteresis pose_;
  Hysteresis vision_;
  Hysteresis fence_;
  Hysteresis battery_;
  Hysteresis link_;
  vision::LowInlierRun low_run_;
  bool pose_fresh_ = false;
  bool vision_fresh_ = false;
};

}  // namespace fbpf::core::control
