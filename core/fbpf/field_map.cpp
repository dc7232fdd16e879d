#include "core/fbpf/field_map.hpp"

#include <algorithm>
#include <cstddef>

namespace fbpf::core::pf {

void compute_field_map(const PotentialField& field, std::span<const Feature> features,
                       const Vec2& goal_image, const FieldMapSpec& spec, FieldMap& out) {
  const int step = std::max(1, spec.step_px);
  out.columns = std::max(0, spec.width_px / step);
  out.rows = std::max(0, spec.height_px / step);
  out.cells.resize(static_cast<std::size_t>(out.columns) * static_cast<std::size_t>(out.rows));
  const double half = 0.5 * step;
  std::size_t i = 0;
  for (int row = 0; row < out.rows; ++row) {
    for (int column = 0; column < out.columns; ++column, ++i) {
      FieldMapCell& cell = out.cells[i];
      cell.pc_px = Vec2(half + column * step, half + row * step);
      const FieldResult r = field.evaluate(features, goal_image, cell.pc_px);
      cell.force = r.force;
      cell.v = r.v;
      cell.goal_friendly = r.v.dot(r.goal_image) > 0.0;
    }
  }
}

}  // namespace fbpf::core::pf
