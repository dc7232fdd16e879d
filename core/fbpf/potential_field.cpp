#include "core/fbpf/potential_field.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/range_error.hpp"

namespace fbpf::core::pf {

namespace {

bool finite(const Vec2& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y());
}

}  // namespace

Expected<void> validate(const FieldParams& params) {
  const Interval unit{.min = 0.0, .max = 1.0};
  if (auto ok = check_range("lambda", params.lambda, unit); !ok) {
    return ok;
  }
  // Checked in radians, reported in the configuration's degrees.
  if (!(params.theta_cs_hat_rad > 0.0 && params.theta_cs_hat_rad < 2.0 * std::numbers::pi)) {
    return range_error("theta_cs_deg", params.theta_cs_hat_rad / kDegToRad,
                       Interval{.min = 0.0, .max = 360.0, .min_open = true, .max_open = true});
  }
  if (auto ok = check_range("r_px", params.r_px, {.min = 0.0}); !ok) {
    return ok;
  }
  if (auto ok = check_range("s_px", params.s_px, {.min = 0.0, .min_open = true}); !ok) {
    return ok;
  }
  if (params.pc_px && !finite(*params.pc_px)) {
    return make_error("pc_px: must be finite", "pc_px");
  }
  return check_range("repulsive_weight", params.repulsive_weight, unit);
}

double attractive_charge(double theta_rad, double theta_cs_rad) {
  return theta_rad <= theta_cs_rad ? 1.0 - theta_rad / theta_cs_rad : 0.0;
}

Vec2 charge_force(const Vec2& p_hat_px, double q, double r_px, double s_px) {
  const double d = p_hat_px.norm();
  if (d < r_px || d == 0.0) {
    return Vec2::Zero();
  }
  // The paper writes u_i = (cos φ_i, sin φ_i) with φ_i = atan2(û_i, v̂_i), which swaps the axes
  // of p̂_i. Attraction means the unit vector towards the feature, u_i = p̂_i / d_i: that is
  // what is used here (docs/design.md §4 item 3).
  const Vec2 u = p_hat_px / d;
  const double ramp = d <= r_px + s_px ? (d - r_px) / s_px : 1.0;
  return ramp * q * u;
}

Expected<PotentialField> PotentialField::create(const FieldParams& params) {
  if (auto ok = validate(params); !ok) {
    return Unexpected(ok.error());
  }
  return PotentialField(params);
}

PotentialField::PotentialField(const FieldParams& params)
    : params_(params),
      theta_cs_rad_(core::pf::theta_cs_rad(params)),
      cos_theta_cs_(std::cos(theta_cs_rad_)),
      inv_theta_cs_(1.0 / theta_cs_rad_),
      inv_s_(1.0 / params.s_px) {}

FieldResult PotentialField::evaluate(std::span<const Feature> features, const Vec2& goal_image,
                                     const Vec2& pc_px, std::span<Charge> charges) const {
  FieldResult result;
  const double goal_norm = goal_image.norm();
  if (!finite(goal_image) || !finite(pc_px) || goal_norm == 0.0) {
    // No goal direction, or nowhere to evaluate: θ_i is undefined, so nothing is charged and
    // the command is zero (the vehicle holds).
    for (const Feature& feature : features) {
      result.rejected += finite(feature.p_px) ? 0U : 1U;
    }
    return result;
  }
  const Vec2 g = goal_image / goal_norm;
  result.goal_image = g;
  const bool record = !charges.empty();
  const bool repulsive = params_.repulsive_weight > 0.0;
  const double r = params_.r_px;
  const double s = params_.s_px;

  Vec2 force = Vec2::Zero();
  for (const Feature& feature : features) {
    if (!finite(feature.p_px)) {
      ++result.rejected;
      continue;
    }
    if (!feature.inlier && !repulsive) {
      continue;  // the paper charges inliers only
    }
    const Vec2 p_hat = feature.p_px - pc_px;
    const double d2 = p_hat.squaredNorm();
    const std::size_t index = result.charged++;
    if (!record) {
      // Fast path: terms that are exactly zero are skipped before the arccos, and divisions
      // become products with reciprocals (equal to the recorded path within a few ulp).
      if (d2 < r * r || d2 == 0.0) {
        continue;  // dead zone (eq. 5)
      }
      const double inv_d = 1.0 / std::sqrt(d2);
      const double d = d2 * inv_d;
      double q = -params_.repulsive_weight;
      if (feature.inlier) {
        const double cos_theta = std::clamp(p_hat.dot(g) * inv_d, -1.0, 1.0);
        if (cos_theta < cos_theta_cs_) {
          continue;  // θ > θ_cs: neutral
        }
        q = 1.0 - std::acos(cos_theta) * inv_theta_cs_;  // eq. (4)
      }
      const double ramp = d <= r + s ? (d - r) * inv_s_ : 1.0;
      force += (ramp * q * inv_d) * p_hat;  // u_i = p̂_i / d_i, see charge_force()
      continue;
    }
    Charge& c = charges[index];
    c.p_px = feature.p_px;
    c.p_hat_px = p_hat;
    c.d_px = std::sqrt(d2);
    // A feature exactly at p_c has no bearing: θ = 0 by convention; its force is zero anyway.
    c.theta_rad = c.d_px > 0.0 ? std::acos(std::clamp(p_hat.dot(g) / c.d_px, -1.0, 1.0)) : 0.0;
    c.q =
        feature.inlier ? attractive_charge(c.theta_rad, theta_cs_rad_) : -params_.repulsive_weight;
    c.f = charge_force(p_hat, c.q, r, s);
    c.inlier = feature.inlier;
    force += c.f;
  }

  result.force = force;
  const double force_norm = force.norm();
  if (force_norm > 0.0 && std::isfinite(force_norm)) {
    const Vec2 v_f = force / force_norm;
    result.v_f = v_f;
    result.v = params_.lambda * g + (1.0 - params_.lambda) * v_f;
  } else {
    result.v = g;  // |f| = 0: the feature action is absent, the goal velocity alone (eq. 10)
  }
  return result;
}

}  // namespace fbpf::core::pf
