// The potential field map (the paper's Fig. 3c): the field evaluated over a grid of p_c.
// Thread context: reentrant.
#pragma once

#include <span>
#include <vector>

#include "core/fbpf/potential_field.hpp"

namespace fbpf::core::pf {

struct FieldMapSpec {
  int width_px = 720;
  int height_px = 480;
  int step_px = 20;  // grid spacing; cells are at (step/2 + i·step, step/2 + j·step)
};

struct FieldMapCell {
  Vec2 pc_px = Vec2::Zero();
  Vec2 force = Vec2::Zero();  // f at this p_c, not normalized (the paper draws it so)
  Vec2 v = Vec2::Zero();      // v̄ at this p_c (eq. 11)
  // Goal-friendly: v̄ has a positive component along v̄_g (the paper's yellow zone);
  // otherwise feature-friendly (red).
  bool goal_friendly = true;
};

struct FieldMap {
  int columns = 0;
  int rows = 0;
  std::vector<FieldMapCell> cells;  // row-major, rows × columns
};

// Fills `out` (reusing its storage) with the field over the grid of `spec`.
void compute_field_map(const PotentialField& field, std::span<const Feature> features,
                       const Vec2& goal_image, const FieldMapSpec& spec, FieldMap& out);

}  // namespace fbpf::core::pf
