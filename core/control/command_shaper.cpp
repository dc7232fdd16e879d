#include "core/control/command_shaper.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace fbpf::core::control {

namespace {

Eigen::Matrix2d yaw_rotation(double yaw_rad) {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

}  // namespace

Expected<CommandShaper> CommandShaper::create(const ShapingParams& params,
                                              const pf::FieldParams& field,
                                              const pf::ImageBodyMap& image_body) {
  auto potential = pf::PotentialField::create(field);
  if (!potential) {
    return Unexpected(potential.error());
  }
  return CommandShaper(params, std::move(*potential), image_body);
}

CommandShaper::CommandShaper(const ShapingParams& params, pf::PotentialField field,
                             const pf::ImageBodyMap& image_body)
    : params_(params),
      field_(std::move(field)),
      image_body_(image_body),
      pc_px_(field_.params().pc_px.value_or(image_body.optical_centre_px())),
      lambda0_(field_.params().lambda),
      lambda_(lambda0_),
      action_filter_(params.feature_cutoff_hz, Eigen::Vector2d::Zero()),
      progress_filter_(params.lambda_adapt.progress_cutoff_hz, 0.0) {}

void CommandShaper::reset() {
  lambda_ = lambda0_;
  action_filter_.clear();
  progress_filter_.clear();
}

Expected<void> CommandShaper::retune(const pf::FieldParams& field) {
  auto potential = pf::PotentialField::create(field);
  if (!potential) {
    return Unexpected(potential.error());
  }
  field_ = std::move(*potential);
  pc_px_ = field_.params().pc_px.value_or(image_body_.optical_centre_px());
  lambda0_ = field_.params().lambda;
  const LambdaAdaptParams& a = params_.lambda_adapt;
  lambda_ = a.enabled ? std::clamp(lambda0_, a.lambda_min, a.lambda_max) : lambda0_;
  return {};
}

ShapedCommand CommandShaper::shape(const ShapingInput& in) {
  ShapedCommand out;
  const double goal_speed = in.goal_velocity_mps.norm();
  if (!(goal_speed > 0.0) || !std::isfinite(goal_speed)) {
    out.lambda = lambda_;
    return out;  // no goal direction: hold (zero velocity)
  }
  const Eigen::Vector2d goal_dir = in.goal_velocity_mps / goal_speed;
  const Eigen::Matrix2d world_body = yaw_rotation(in.yaw_rad);

  Eigen::Vector2d action = goal_dir;
  if (!in.goal_only && !in.features.empty()) {
    const pf::Vec2 goal_image = image_body_.body_to_image(world_body.transpose() * goal_dir);
    const pf::FieldResult field = field_.evaluate(in.features, goal_image, pc_px_);
    if (field.v_f) {
      const Eigen::Vector2d body = image_body_.image_to_body(*field.v_f);
      const double n = body.norm();
      if (n > 0.0 && std::isfinite(n)) {
        action = world_body * (body / n);
        out.feature_present = true;
      }
    }
  }
  out.feature_action = action_filter_.update(action, in.dt_s);

  out.progress_mps = progress_filter_.update(in.velocity_mps.dot(goal_dir), in.dt_s);
  if (!in.goal_only) {
    adapt_lambda(in, goal_speed);
  }
  out.lambda = in.goal_only ? 1.0 : lambda_;
  out.blended = out.lambda * goal_dir + (1.0 - out.lambda) * out.feature_action;
  out.v_mps = goal_speed * out.blended;
  return out;
}

void CommandShaper::adapt_lambda(const ShapingInput& in, double goal_speed_mps) {
  const LambdaAdaptParams& a = params_.lambda_adapt;
  if (!a.enabled || !(in.dt_s > 0.0)) {
    return;
  }
  const auto thin = static_cast<std::size_t>(a.thin_inliers);
  if (in.inlier_count < thin) {
    lambda_ -= a.lower_rate_per_s * in.dt_s;
  } else if (progress_filter_.value() < a.stall_ratio * goal_speed_mps) {
    lambda_ += a.raise_rate_per_s * in.dt_s;
  } else {
    const double step = a.relax_rate_per_s * in.dt_s;
    lambda_ += std::clamp(lambda0_ - lambda_, -step, step);
  }
  lambda_ = std::clamp(lambda_, a.lambda_min, a.lambda_max);
}

}  // namespace fbpf::core::control
