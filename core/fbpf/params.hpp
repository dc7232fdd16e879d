// Parameters of the Feature Based Potential Field (docs/design.md §4, the paper's eqs. 1-10).
#pragma once

#include <numbers>
#include <optional>

#include <Eigen/Core>

#include "core/common/expected.hpp"
#include "core/common/units.hpp"

// core/fbpf's namespace is fbpf::core::pf: fbpf::core::fbpf would shadow the top namespace.
namespace fbpf::core::pf {

using Vec2 = Eigen::Vector2d;

// Defaults are the paper's flight settings (λ = 0.45, θ̂_cs = 30°, p_c = p_o) with the dead zone
// and spread of its Fig. 3 (r = 50 px, s = 150 px), which the paper gives for no other setting.
struct FieldParams {
  // Blend weight of the goal direction in v̄ = λ·v̄_g + (1−λ)·v̄_f; in [0, 1].
  double lambda = 0.45;
  // Central angle θ̂_cs of the circular segment of neutral charges, in (0, 2π) rad.
  // θ_cs = π − θ̂_cs/2 is the largest bearing from the goal direction that still attracts.
  double theta_cs_hat_rad = 30.0 * kDegToRad;
  // Dead-zone radius r: charges closer than r to p_c exert no force; ≥ 0 px.
  double r_px = 50.0;
  // Spread s: the force ramps linearly from 0 at d = r to full at d = r + s; > 0 px.
  double s_px = 150.0;
  // Evaluation point p_c in undistorted image pixels; empty means the optical centre p_o.
  std::optional<Vec2> pc_px;
  // Repulsive charges for outlier features (the paper's future work). 0 switches them off, as
  // in the paper; w in (0, 1] gives every outlier the charge q = −w, whatever its bearing.
  double repulsive_weight = 0.0;
};

// θ_cs = π − θ̂_cs / 2 (the paper's eq. 3).
[[nodiscard]] inline double theta_cs_rad(const FieldParams& params) {
  return std::numbers::pi - params.theta_cs_hat_rad / 2.0;
}

// Checks every parameter's range; the error names the parameter, its value and the range.
[[nodiscard]] Expected<void> validate(const FieldParams& params);

}  // namespace fbpf::core::pf
