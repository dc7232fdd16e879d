#include "daemon/fbpf/field_figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/common/units.hpp"
#include "core/fbpf/field_map.hpp"

namespace fbpf::tool {

namespace {

using core::pf::Charge;
using core::pf::FieldResult;
using core::pf::Vec2;

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGoalBlue(255, 120, 0);
const cv::Scalar kFeatureGreen(40, 200, 40);
const cv::Scalar kCommandRed(30, 30, 230);
const cv::Scalar kYellow(0, 215, 255);
const cv::Scalar kRed(40, 40, 210);
constexpr int kCaptionBarPx = 34;
constexpr double kArrowLengthPx = 150.0;

cv::Point to_point(const Vec2& p) {
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}

cv::Mat to_bgr(const cv::Mat& frame) {
  cv::Mat bgr;
  if (frame.channels() == 1) {
    cv::cvtColor(frame, bgr, cv::COLOR_GRAY2BGR);
  } else {
    bgr = frame.clone();
  }
  return bgr;
}

cv::Mat dimmed(const cv::Mat& bgr, double keep) {
  cv::Mat out;
  bgr.convertTo(out, -1, keep, 255.0 * (1.0 - keep) * 0.35);
  return out;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& colour,
          int thickness = 1) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, thickness + 2, cv::LINE_AA);
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

void arrow(cv::Mat& img, const Vec2& from, const Vec2& vec, const cv::Scalar& colour, int thickness,
           double tip = 0.15) {
  if (vec.norm() < 1e-9) {
    return;
  }
  cv::arrowedLine(img, to_point(from), to_point(from + vec), kBlack, thickness + 2, cv::LINE_AA, 0,
                  tip);
  cv::arrowedLine(img, to_point(from), to_point(from + vec), colour, thickness, cv::LINE_AA, 0,
                  tip);
}

cv::Scalar charge_colour(double q) {
  // Neutral charges green, attractive ones from cyan to deep blue as q grows (the paper's
  // Fig. 2 colours: blue attractive, green neutral).
  cv::Mat one(1, 1, CV_8UC1, cv::Scalar(static_cast<int>(std::clamp(q, 0.0, 1.0) * 255.0)));
  cv::Mat coloured;
  cv::applyColorMap(one, coloured, cv::COLORMAP_JET);
  const cv::Vec3b c = coloured.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

void draw_features(cv::Mat& img, std::span<const core::pf::Feature> features) {
  for (const auto& f : features) {
    if (!std::isfinite(f.p_px.x()) || !std::isfinite(f.p_px.y())) {
      continue;
    }
    if (f.inlier) {
      cv::circle(img, to_point(f.p_px), 4, kFeatureGreen, -1, cv::LINE_AA);
      cv::circle(img, to_point(f.p_px), 4, kBlack, 1, cv::LINE_AA);
    } else {
      cv::drawMarker(img, to_point(f.p_px), kRed, cv::MARKER_TILTED_CROSS, 9, 2, cv::LINE_AA);
    }
  }
}

void draw_pc(cv::Mat& img, const Vec2& pc) {
  cv::drawMarker(img, to_point(pc), kBlack, cv::MARKER_CROSS, 18, 4, cv::LINE_AA);
  cv::drawMarker(img, to_point(pc), kWhite, cv::MARKER_CROSS, 18, 2, cv::LINE_AA);
}

cv::Mat with_caption(const cv::Mat& panel, const std::string& caption) {
  cv::Mat out(panel.rows + kCaptionBarPx, panel.cols, CV_8UC3, kWhite);
  panel.copyTo(out(cv::Rect(0, kCaptionBarPx, panel.cols, panel.rows)));
  cv::putText(out, caption, {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.65, kBlack, 1, cv::LINE_AA);
  return out;
}

// (b): the neutral segment, the dead zone and the ramp's end around p_c, every charged feature
// coloured by q over a heat map of the charges, and a colour bar.
cv::Mat charge_panel(const FieldFigureInput& in, const cv::Mat& base,
                     std::span<const Charge> charges, const FieldResult& result) {
  cv::Mat panel = dimmed(base, 0.45);
  const auto& params = in.field->params();
  const double theta_cs = in.field->theta_cs();

  // Heat map: Gaussian splats of q, shown where the charge is positive.
  cv::Mat heat(panel.size(), CV_32FC1, cv::Scalar(0));
  for (const Charge& c : charges) {
    if (c.q > 0.0) {
      cv::circle(heat, to_point(c.p_px), 3, cv::Scalar(c.q), -1, cv::LINE_AA);
    }
  }
  cv::GaussianBlur(heat, heat, cv::Size(0, 0), 14.0);
  double max_heat = 0.0;
  cv::minMaxLoc(heat, nullptr, &max_heat);
  if (max_heat > 0.0) {
    cv::Mat heat8;
    heat.convertTo(heat8, CV_8UC1, 255.0 / max_heat);
    cv::Mat heat_bgr;
    cv::applyColorMap(heat8, heat_bgr, cv::COLORMAP_INFERNO);
    cv::Mat alpha;
    heat.convertTo(alpha, CV_32FC1, 0.8 / max_heat);
    cv::Mat panel_f, heat_f;
    panel.convertTo(panel_f, CV_32FC3);
    heat_bgr.convertTo(heat_f, CV_32FC3);
    cv::Mat alpha3;
    cv::merge(std::vector<cv::Mat>{alpha, alpha, alpha}, alpha3);
    panel_f = panel_f.mul(cv::Scalar::all(1.0) - alpha3) + heat_f.mul(alpha3);
    panel_f.convertTo(panel, CV_8UC3);
  }

  // The neutral circular segment: bearings beyond θ_cs from the goal direction.
  const double goal_angle = std::atan2(result.goal_image.y(), result.goal_image.x());
  const double radius = std::hypot(panel.cols, panel.rows);
  std::vector<cv::Point> wedge = {to_point(in.pc_px)};
  constexpr int kWedgeSteps = 32;
  for (int i = 0; i <= kWedgeSteps; ++i) {
    const double a =
        goal_angle + theta_cs + (2.0 * (std::numbers::pi - theta_cs)) * i / kWedgeSteps;
    wedge.push_back(to_point(in.pc_px + radius * Vec2(std::cos(a), std::sin(a))));
  }
  cv::Mat overlay = panel.clone();
  cv::fillPoly(overlay, std::vector<std::vector<cv::Point>>{wedge}, cv::Scalar(90, 160, 90));
  cv::addWeighted(overlay, 0.35, panel, 0.65, 0.0, panel);
  for (const double side : {-1.0, 1.0}) {
    const double a = goal_angle + side * theta_cs;
    cv::line(panel, to_point(in.pc_px),
             to_point(in.pc_px + radius * Vec2(std::cos(a), std::sin(a))), cv::Scalar(90, 200, 90),
             1, cv::LINE_AA);
  }
  cv::circle(panel, to_point(in.pc_px), static_cast<int>(params.r_px), kWhite, 1, cv::LINE_AA);
  cv::circle(panel, to_point(in.pc_px), static_cast<int>(params.r_px + params.s_px),
             cv::Scalar(200, 200, 200), 1, cv::LINE_4);

  for (const Charge& c : charges) {
    cv::circle(panel, to_point(c.p_px), 5, charge_colour(c.q), -1, cv::LINE_AA);
    cv::circle(panel, to_point(c.p_px), 5, kBlack, 1, cv::LINE_AA);
  }
  arrow(panel, in.pc_px, 0.6 * kArrowLengthPx * result.goal_image, kGoalBlue, 3);
  draw_pc(panel, in.pc_px);

  // Colour bar for q.
  const cv::Rect bar(panel.cols - 40, 40, 16, 200);
  for (int y = 0; y < bar.height; ++y) {
    const double q = 1.0 - static_cast<double>(y) / (bar.height - 1);
    cv::line(panel, {bar.x, bar.y + y}, {bar.x + bar.width, bar.y + y}, charge_colour(q), 1);
  }
  cv::rectangle(panel, bar, kWhite, 1);
  text(panel, "q=1", {bar.x - 10, bar.y - 8}, 0.45, kWhite);
  text(panel, "0", {bar.x + 2, bar.y + bar.height + 18}, 0.45, kWhite);
  return panel;
}

// (c): the field over a grid of p_c; yellow where v̄ has a positive component along the goal,
// red where the features win; arrows are f, not normalized (as the paper draws them).
cv::Mat field_panel(const FieldFigureInput& in, const cv::Mat& base) {
  core::pf::FieldMap map;
  const core::pf::FieldMapSpec spec{
      .width_px = base.cols, .height_px = base.rows, .step_px = in.map_step_px};
  core::pf::compute_field_map(*in.field, in.features, in.goal_image, spec, map);

  cv::Mat zones(base.size(), CV_8UC3, kYellow);
  const int step = std::max(1, in.map_step_px);
  double max_force = 0.0;
  for (const auto& cell : map.cells) {
    const cv::Rect r(static_cast<int>(cell.pc_px.x()) - step / 2,
                     static_cast<int>(cell.pc_px.y()) - step / 2, step, step);
    cv::rectangle(zones, r, cell.goal_friendly ? kYellow : kRed, -1);
    max_force = std::max(max_force, cell.force.norm());
  }
  cv::Mat panel;
  cv::addWeighted(dimmed(base, 0.6), 0.55, zones, 0.45, 0.0, panel);
  for (const auto& f : in.features) {
    if (f.inlier && std::isfinite(f.p_px.x()) && std::isfinite(f.p_px.y())) {
      cv::circle(panel, to_point(f.p_px), 2, kBlack, -1, cv::LINE_AA);
    }
  }
  const double scale = max_force > 0.0 ? 0.9 * step / max_force : 0.0;
  for (const auto& cell : map.cells) {
    const Vec2 f = scale * cell.force;
    if (f.norm() < 1.0) {
      cv::circle(panel, to_point(cell.pc_px), 1, kBlack, -1);
      continue;
    }
    cv::arrowedLine(panel, to_point(cell.pc_px - 0.5 * f), to_point(cell.pc_px + 0.5 * f), kBlack,
                    1, cv::LINE_AA, 0, 0.3);
  }
  draw_pc(panel, in.pc_px);
  arrow(panel, {40.0, panel.rows - 40.0}, 60.0 * in.goal_image.normalized(), kGoalBlue, 3);
  text(panel, "goal", {20, panel.rows - 8}, 0.5, kGoalBlue);
  return panel;
}

// (d): the command at p_c.
cv::Mat command_panel(const FieldFigureInput& in, const cv::Mat& base, const FieldResult& result) {
  cv::Mat panel = dimmed(base, 0.5);
  draw_features(panel, in.features);
  arrow(panel, in.pc_px, kArrowLengthPx * result.goal_image, kGoalBlue, 4);
  if (result.v_f) {
    arrow(panel, in.pc_px, kArrowLengthPx * *result.v_f, kFeatureGreen, 4);
  }
  arrow(panel, in.pc_px, kArrowLengthPx * result.v, kCommandRed, 5);
  draw_pc(panel, in.pc_px);
  char line[96];
  const double lambda = in.field->params().lambda;
  std::snprintf(line, sizeof line, "lambda = %.2f   |v| = %.3f", lambda, result.v.norm());
  text(panel, line, {14, 30}, 0.6, kWhite);
  text(panel, "v_g (goal)", {14, 60}, 0.6, kGoalBlue, 2);
  text(panel, result.v_f ? "v_f (features)" : "v_f absent (|f| = 0)", {14, 88}, 0.6, kFeatureGreen,
       2);
  text(panel, "v = lambda v_g + (1 - lambda) v_f", {14, 116}, 0.6, kCommandRed, 2);
  return panel;
}

}  // namespace

cv::Mat render_field_figure(const FieldFigureInput& in) {
  const cv::Mat base = to_bgr(in.frame);
  std::vector<Charge> charges(in.features.size());
  const FieldResult result = in.field->evaluate(in.features, in.goal_image, in.pc_px, charges);
  charges.resize(result.charged);

  cv::Mat a = base.clone();
  draw_features(a, in.features);
  std::size_t inliers = 0;
  for (const auto& f : in.features) {
    inliers += f.inlier ? 1 : 0;
  }
  const auto& p = in.field->params();
  char caption[160];
  std::snprintf(caption, sizeof caption, "(a) frame: %zu features, %zu inliers", in.features.size(),
                inliers);
  const cv::Mat pa = with_caption(a, caption);
  std::snprintf(caption, sizeof caption,
                "(b) charges at p_c (theta_cs^ = %.0f deg, r = %.0f, s = %.0f px)",
                p.theta_cs_hat_rad / core::kDegToRad, p.r_px, p.s_px);
  const cv::Mat pb = with_caption(charge_panel(in, base, charges, result), caption);
  const cv::Mat pc =
      with_caption(field_panel(in, base),
                   "(c) potential field map: goal-friendly (yellow), feature-friendly (red)");
  std::snprintf(caption, sizeof caption, "(d) v_g, v_f and v at p_c = (%.0f, %.0f)", in.pc_px.x(),
                in.pc_px.y());
  const cv::Mat pd = with_caption(command_panel(in, base, result), caption);

  cv::Mat top, bottom, figure;
  const cv::Mat gap(pa.rows, 8, CV_8UC3, kWhite);
  cv::hconcat(std::vector<cv::Mat>{pa, gap, pb}, top);
  cv::hconcat(std::vector<cv::Mat>{pc, gap, pd}, bottom);
  const cv::Mat vgap(8, top.cols, CV_8UC3, kWhite);
  cv::vconcat(std::vector<cv::Mat>{top, vgap, bottom}, figure);
  return figure;
}

}  // namespace fbpf::tool
