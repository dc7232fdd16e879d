// Command shaping (the paper's eq. 11 in the world frame): the goal velocity v_g and the
// feature velocity of core/fbpf's PotentialField are blended with λ and scaled to |v_g|:
//
//   ĝ_w  = v_g / |v_g|                                  goal direction, world
//   v̄_f  = field at p_c for the image of ĝ (K·R through the camera mounting and the yaw)
//   a    = R(yaw) · image_to_body(v̄_f), normalised      feature action, world (ĝ_w if absent)
//   ã    = first-order low-pass of a (feature_cutoff_hz, 20 Hz as the paper)
//   v̄    = λ·ĝ_w + (1 − λ)·ã                            |v̄| ≤ 1, not re-normalised
//   v    = |v_g| · v̄                                    the commanded horizontal velocity
//
// The blend happens in the world frame so that the low-pass state survives yaw changes; with
// square pixels (f_x = f_y, no skew) it equals the paper's blend in the image, mapped back.
// When the feature action is absent (|f| = 0, no features) its input is ĝ_w, so v̄ → ĝ_w: the
// goal velocity alone (the paper), reached without a jump. In goal-only mode (vision lost,
// failsafe) λ = 1 and the filter follows ĝ_w, so features come back without a jump.
// λ adaptation (optional): LambdaAdaptParams documents the bounded rule.
// Thread context: thread-bound (owned by one controller); create() may allocate.
#pragma once

#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "core/common/expected.hpp"
#include "core/control/low_pass.hpp"
#include "core/control/params.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "core/fbpf/potential_field.hpp"

namespace fbpf::core::control {

struct ShapedCommand {
  Eigen::Vector2d v_mps = Eigen::Vector2d::Zero();           // commanded velocity, world
  Eigen::Vector2d feature_action = Eigen::Vector2d::Zero();  // ã, world
  Eigen::Vector2d blended = Eigen::Vector2d::Zero();         // v̄, world
  bool feature_present = false;                              // v̄_f defined this step
  double lambda = 0.0;                                       // λ used
  double progress_mps = 0.0;                                 // low-passed ⟨v, ĝ_w⟩
};

struct ShapingInput {
  Eigen::Vector2d goal_velocity_mps = Eigen::Vector2d::Zero();  // v_g, world
  double yaw_rad = 0.0;
  std::span<const pf::Feature> features;  // empty: no feature action
  std::size_t inlier_count = 0;
  bool goal_only = false;                                  // λ = 1 (vision failsafe)
  Eigen::Vector2d velocity_mps = Eigen::Vector2d::Zero();  // estimated, world (progress)
  double dt_s = 0.0;
};

class CommandShaper {
 public:
  static Expected<CommandShaper> create(const ShapingParams& params, const pf::FieldParams& field,
                                        const pf::ImageBodyMap& image_body);

  // Starts a navigation: λ back to λ₀, filters cleared.
  void reset();
  // New field parameters in flight (the daemon's `set`): λ₀ and the field change, λ jumps to
  // the new λ₀ (clamped to the adaptation bounds when adapting), the filters keep their state.
  // Fails, changing nothing, when `field` is out of range. No allocation.
  [[nodiscard]] Expected<void> retune(const pf::FieldParams& field);
  [[nodiscard]] const pf::FieldParams& field() const { return field_.params(); }

  [[nodiscard]] ShapedCommand shape(const ShapingInput& in);

  [[nodiscard]] double lambda() const { return lambda_; }
  [[nodiscard]] const pf::ImageBodyMap& image_body() const { return image_body_; }

 private:
  CommandShaper(const ShapingParams& params, pf::PotentialField field,
                const pf::ImageBodyMap& image_body);
  void adapt_lambda(const ShapingInput& in, double goal_speed_mps);

  ShapingParams params_;
  pf::PotentialField field_;
  pf::ImageBodyMap image_body_;
  Eigen::Vector2d pc_px_;
  double lambda0_;
  double lambda_;
  LowPass<Eigen::Vector2d> action_filter_;
  LowPass<double> progress_filter_;
};

}  // namespace fbpf::core::control
