// The Feature Based Potential Field: charges, forces, total force and the blended command, the
// paper's eqs. (1)-(10) as docs/design.md §4 reads them. Pure: no I/O, no clock, no allocation.
// Thread context: a PotentialField is immutable after create(); evaluate() is reentrant.
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include "core/common/expected.hpp"
#include "core/fbpf/params.hpp"

namespace fbpf::core::pf {

// One image feature in undistorted image pixels (u right, v down).
struct Feature {
  Vec2 p_px = Vec2::Zero();
  bool inlier = true;
};

// What one charged feature contributes at p_c.
struct Charge {
  Vec2 p_px = Vec2::Zero();      // the feature
  Vec2 p_hat_px = Vec2::Zero();  // p̂_i = p_i − p_c (eq. 1)
  double d_px = 0.0;             // d_i = |p̂_i| (eq. 8)
  double theta_rad = 0.0;        // θ_i, bearing from the goal direction, in [0, π] (eq. 2)
  double q = 0.0;                // charge: q_i ∈ [0, 1] for inliers (eq. 4), −w for outliers
  Vec2 f = Vec2::Zero();         // force f_i at p_c (eqs. 5-7)
  bool inlier = true;
};

// The result at one p_c, in image coordinates.
struct FieldResult {
  // v̄_g: the goal direction as a unit vector; zero when the goal direction is undefined.
  Vec2 goal_image = Vec2::Zero();
  // f = Σ f_i (eq. 9).
  Vec2 force = Vec2::Zero();
  // v̄_f = f / |f| (eq. 10 left); empty when |f| = 0: the feature action is then absent.
  std::optional<Vec2> v_f;
  // v̄ = λ·v̄_g + (1−λ)·v̄_f (the paper's eq. 11, not re-normalized); v̄_g alone when v̄_f is
  // empty; zero when the goal direction is undefined (no goal, zero or non-finite v_g).
  Vec2 v = Vec2::Zero();
  // Features that entered the sum (inliers, and outliers when repulsion is on).
  std::size_t charged = 0;
  // Features ignored because a coordinate was NaN or infinite.
  std::size_t rejected = 0;
};

// Bearing-based charge of an attractive (inlier) feature, eq. (4):
// q = 1 − θ/θ_cs for θ ≤ θ_cs, else 0. θ = θ_cs gives exactly 0.
[[nodiscard]] double attractive_charge(double theta_rad, double theta_cs_rad);

// Force of a charge q at offset p̂ from p_c, eqs. (5)-(7), with dead zone r and spread s:
// 0 for d < r, ((d − r)/s)·q·u for r ≤ d ≤ r + s, q·u beyond; zero when d = 0.
[[nodiscard]] Vec2 charge_force(const Vec2& p_hat_px, double q, double r_px, double s_px);

class PotentialField {
 public:
  // Fails with the parameter's name when a parameter is out of range (validate()).
  static Expected<PotentialField> create(const FieldParams& params);

  // The field at p_c for the goal direction `goal_image` (any length; only its direction
  // counts). `charges`, when not empty, receives the terms of the charged features in input
  // order (result.charged of them); it must then hold at least features.size() entries.
  [[nodiscard]] FieldResult evaluate(std::span<const Feature> features, const Vec2& goal_image,
                                     const Vec2& pc_px, std::span<Charge> charges = {}) const;

  [[nodiscard]] const FieldParams& params() const { return params_; }
  [[nodiscard]] double theta_cs() const { return theta_cs_rad_; }

 private:
  explicit PotentialField(const FieldParams& params);

  FieldParams params_;
  double theta_cs_rad_;
  double cos_theta_cs_;
  double inv_theta_cs_;
  double inv_s_;
};

}  // namespace fbpf::core::pf
