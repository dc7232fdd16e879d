#include "daemon/world/modes.hpp"

namespace fbpf::world {

namespace vision = core::vision;
using core::sim::TrialSetup;

const std::vector<Mode>& experiment_modes() {
  static const std::vector<Mode> modes = {
      {"straight", "λ = 1: the goal direction alone (the paper's baseline)",
       [](TrialSetup& s) { s.field.lambda = 1.0; }},
      {"fbpf", "the paper's flight settings: λ = 0.45, θ̂_cs = 30°, p_c = p_o; homography inliers",
       [](TrialSetup&) {}},
      {"fbpf-fmodel", "fbpf with the paper's fundamental-matrix (8-point RANSAC) inlier test",
       [](TrialSetup& s) { s.tracker.model = vision::InlierModel::kFundamental; }},
      {"fbpf-repulsive", "fbpf with repulsive outliers (q = −0.25)",
       [](TrialSetup& s) { s.field.repulsive_weight = kRepulsiveWeight; }},
      {"fbpf-adaptive", "fbpf with λ adapted while flying (core/control's rule)",
       [](TrialSetup& s) { s.control.shaping.lambda_adapt.enabled = true; }},
      {"fbpf-grid", "fbpf with the tracker's grid selection (best corner per cell)",
       [](TrialSetup& s) { s.tracker.selection = vision::FeatureSelection::kGrid; }},
  };
  return modes;
}

const Mode* find_mode(const std::string& name) {
  for (const Mode& m : experiment_modes()) {
    if (m.name == name) {
      return &m;
    }
  }
  return nullptr;
}

std::string mode_names() {
  std::string list;
  for (const Mode& m : experiment_modes()) {
    list += (list.empty() ? "" : ", ") + m.name;
  }
  return list;
}

}  // namespace fbpf::world
