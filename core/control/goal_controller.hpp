// The goal controller: a planar position goal at constant height → the goal velocity v_g.
// Saturated proportional law: speed = clamp(cruise · d / slowdown_radius, min_speed, cruise)
// towards the goal, d the horizontal distance; zero once d ≤ goal_radius (reached).
// Thread context: pure functions, reentrant.
#pragma once

#include <Eigen/Core>

#include "core/control/params.hpp"

namespace fbpf::core::control {

struct GoalVelocity {
  Eigen::Vector2d v_mps = Eigen::Vector2d::Zero();  // v_g, world frame
  double distance_m = 0.0;                          // horizontal distance to the goal
  bool reached = false;                             // distance ≤ goal_radius
};

[[nodiscard]] GoalVelocity goal_velocity(const GoalParams& params,
                                         const Eigen::Vector2d& position_m,
                                         const Eigen::Vector2d& goal_m);

}  // namespace fbpf::core::control
