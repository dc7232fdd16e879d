// A closed loop for the controller's tests: the controller at 100 Hz, the plant at 1 kHz, the
// pose sampled from the plant every control step (as a latest-value cell would hold it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/control/flight_controller.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "tests/unit/control/plant.hpp"

namespace fbpf::core::control::testing {

constexpr std::int64_t kStepNs = 10 * kNsPerMs;

inline pf::ImageBodyMap test_camera() {
  Eigen::Matrix3d k;
  k << 208.0, 0.0, 360.0, 0.0, 208.0, 240.0, 0.0, 0.0, 1.0;
  return pf::ImageBodyMap::create(k, pf::downward_camera_rotation()).value();
}

// A geofence around a 4 m × 3 m arena with the vehicle starting at (0.5, 1.5).
inline ControlParams test_params() {
  ControlParams p;
  p.geofence.x_min_m = -0.5;
  p.geofence.x_max_m = 4.5;
  p.geofence.y_min_m = -0.5;
  p.geofence.y_max_m = 3.5;
  return p;
}

class Rig {
 public:
  explicit Rig(const ControlParams& params = test_params(),
               const pf::FieldParams& field = pf::FieldParams{},
               const PlantParams& plant_params = {})
      : controller(FlightController::create(params, field, test_camera()).value()),
        plant(plant_params) {
    plant.position_m = Vec3(0.5, 1.5, 0.0);
  }

  // One control step at t_ns, then the plant runs until the next one.
  const StepOutput& tick(const Command& command = {}) {
    if (pose_enabled) {
      pose = plant.pose(t_ns);
    }
    if (vision_source) {
      vision = vision_source(*this);
    }
    if (battery_live) {
      vehicle.battery_stamp_ns = t_ns;  // a reading every step
    }
    if (link_live) {
      vehicle.link_alive_ns = t_ns;  // the link delivers every step
    }
    const FlightSubState before = last.sub_state;
    last = controller.step(t_ns, pose, vision, command, vehicle);
    for (const Event& e : last.events) {
      events.push_back(e);
    }
    if (last.sub_state != before) {
      sub_states.push_back({t_ns, last.sub_state});
    }
    for (int i = 0; i < 10; ++i) {
      plant.advance(last.setpoint, 1e-3);
    }
    t_ns += kStepNs;
    return last;
  }

  const StepOutput& command(CommandKind kind, std::uint32_t id = 1) {
    Command c;
    c.kind = kind;
    c.id = id;
    return tick(c);
  }

  const StepOutput& go_to(double x, double y, std::uint32_t id = 1) {
    Command c;
    c.kind = CommandKind::kGoTo;
    c.id = id;
    c.goal_xy_m = Vec2(x, y);
    return tick(c);
  }

  void run_for(double seconds) {
    const std::int64_t end = t_ns + static_cast<std::int64_t>(seconds * 1e9);
    while (t_ns < end) {
      tick();
    }
  }

  // Runs until `done` or `max_s` seconds; returns whether `done` happened.
  bool run_until(const std::function<bool(const StepOutput&)>& done, double max_s) {
    const std::int64_t end = t_ns + static_cast<std::int64_t>(max_s * 1e9);
    while (t_ns < end) {
      if (done(tick())) {
        return true;
      }
    }
    return false;
  }

  // Vision results on every step: the features `features_of` sees from the rig's pose, with
  // `inliers` inliers (read on each step: the test may change it as it goes).
  void see(std::function<std::vector<pf::Feature>(const Rig&)> features_of,
           const std::size_t& inliers) {
    vision_source = [this, features_of = std::move(features_of), &inliers](const Rig& r) {
      seen = features_of(r);
      VisionInput v;
      v.valid = true;
      v.stamp_ns = r.t_ns;
      v.features = seen;
      v.inlier_count = inliers;
      return v;
    };
  }

  bool run_until_state(FlightState state, double max_s) {
    return run_until([state](const StepOutput& o) { return o.state == state; }, max_s);
  }

  // Arms, takes off and waits for the hover; true when it got there.
  bool take_off() {
    command(CommandKind::kTakeOff);
    return run_until_state(FlightState::kHovering, 10.0);
  }

  // The first event of `kind` (and `reason`, when given) recorded so far, or nullptr.
  [[nodiscard]] const Event* find(EventKind kind, Reason reason = Reason::kNone) const {
    for (const Event& e : events) {
      if (e.kind == kind && (reason == Reason::kNone || e.reason == reason)) {
        return &e;
      }
    }
    return nullptr;
  }

  // Seconds since the rig's clock origin.
  [[nodiscard]] static double seconds_at(std::int64_t t) {
    return static_cast<double>(t - kOriginNs) * 1e-9;
  }
  [[nodiscard]] double now_s() const { return seconds_at(t_ns); }

  static constexpr std::int64_t kOriginNs = 1'000 * kNsPerS;  // an arbitrary monotonic origin
  FlightController controller;
  Plant plant;
  std::int64_t t_ns = kOriginNs;
  bool pose_enabled = true;
  PoseInput pose;
  VisionInput vision;
  std::function<VisionInput(const Rig&)> vision_source;
  VehicleInput vehicle;           // the battery and the link (none by default)
  bool battery_live = false;      // restamp vehicle's battery reading on every step
  bool link_live = false;         // restamp vehicle's link delivery on every step
  std::vector<pf::Feature> seen;  // the features of the latest see() result
  StepOutput last;
  std::vector<Event> events;
  // Every change of the reported sub-state: (t_ns, the sub-state entered).
  std::vector<std::pair<std::int64_t, FlightSubState>> sub_states;
};

}  // namespace fbpf::core::control::testing
