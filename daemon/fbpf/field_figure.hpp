// Renders the paper's Fig. 3 for one frame: (a) the frame and its features, (b) the charge of
// each feature at p_c as a heat map, (c) the potential field map over a grid of p_c with
// goal-friendly (yellow) and feature-friendly (red) zones, (d) v̄_g, v̄_f and v̄ at p_c.
#pragma once

#include <span>

#include <opencv2/core.hpp>

#include "core/fbpf/potential_field.hpp"

namespace fbpf::tool {

struct FieldFigureInput {
  cv::Mat frame;  // 8-bit grey or BGR
  std::span<const core::pf::Feature> features;
  const core::pf::PotentialField* field = nullptr;
  core::pf::Vec2 goal_image = core::pf::Vec2(1.0, 0.0);
  core::pf::Vec2 pc_px = core::pf::Vec2::Zero();
  int map_step_px = 30;  // grid spacing of panel (c)
};

// A BGR image of the four panels, two by two, each at the frame's size, with captions.
[[nodiscard]] cv::Mat render_field_figure(const FieldFigureInput& input);

}  // namespace fbpf::tool
