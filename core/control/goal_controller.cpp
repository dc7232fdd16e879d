#include "core/control/goal_controller.hpp"

#include <algorithm>

namespace fbpf::core::control {

GoalVelocity goal_velocity(const GoalParams& params, const Eigen::Vector2d& position_m,
                           const Eigen::Vector2d& goal_m) {
  GoalVelocity out;
  const Eigen::Vector2d to_goal = goal_m - position_m;
  out.distance_m = to_goal.norm();
  if (!(out.distance_m > params.goal_radius_m)) {
    out.reached = true;  // also d = 0, where the direction is undefined
    return out;
  }
  const double speed =
      std::clamp(params.cruise_speed_mps * out.distance_m / params.slowdown_radius_m,
                 params.min_speed_mps, params.cruise_speed_mps);
  out.v_mps = (speed / out.distance_m) * to_goal;
  return out;
}

}  // namespace fbpf::core::control
