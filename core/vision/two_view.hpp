// Robust two-view inlier tests on point pairs (undistorted pixels):
// - homography: MSAC (truncated quadratic cost) on 4-point samples with local optimisation
//   (least-squares refits on the consensus set), forward transfer error; or OpenCV's
//   USAC_MAGSAC for comparison;
// - fundamental matrix: the paper's 8-point model in RANSAC (MSAC cost), rank 2 enforced,
//   Sampson distance;
// - auto: both, then ORB-SLAM's score ratio R_H = S_H / (S_H + S_F) picks one.
// Points are normalised (Hartley) before fitting. Samples come from a seeded generator that is
// reset on every call, so a call's result depends on its input only. Buffers are sized by the
// constructor; with the fbpf solvers fit() allocates nothing. Thread context: thread-bound.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>

#include "core/vision/tracker.hpp"

namespace fbpf::core::vision {

struct TwoViewParams {
  InlierModel model = InlierModel::kHomography;
  HomographySolver homography_solver = HomographySolver::kFbpf;
  double homography_threshold_px = 1.5;
  double fundamental_threshold_px = 1.0;
  double confidence = 0.995;
  int max_iterations = 1000;
  double auto_homography_ratio = 0.40;
  std::uint64_t seed = 0x5eed;
};

struct TwoViewFit {
  FittedModel model = FittedModel::kNone;
  int inliers = 0;
  cv::Matx33d matrix = cv::Matx33d::zeros();  // H (p1 ≈ H p0) or F (p1ᵀ F p0 = 0), pixels
  double homography_score_ratio = 0.0;        // kAuto only; NaN otherwise
};

// Takes its settings from a tracker configuration.
[[nodiscard]] TwoViewParams two_view_params(const TrackerConfig& config);

class TwoViewEstimator {
 public:
  explicit TwoViewEstimator(std::size_t max_points = 0) { reserve(max_points); }
  void reserve(std::size_t max_points);

  // p0[i] ↔ p1[i]; `inlier[i]` is set to 1 or 0. At most the reserved number of points (more
  // are ignored: kNone). Too few for the model: kNone and no inliers.
  TwoViewFit fit(const TwoViewParams& params, std::span<const cv::Point2f> p0,
                 std::span<const cv::Point2f> p1, std::span<std::uint8_t> inlier);

 private:
  struct Hypothesis {
    cv::Matx33d m = cv::Matx33d::zeros();
    double cost = 0.0;
    int inliers = 0;
  };
  void normalise(std::span<const cv::Point2f> p0, std::span<const cv::Point2f> p1);
  Hypothesis ransac(bool homography, const TwoViewParams& params);
  void score(bool homography, Hypothesis& h, double threshold_sq);
  bool refit(bool homography, const std::vector<std::uint8_t>& mask, cv::Matx33d& out) const;
  void mark(bool homography, const cv::Matx33d& m, double threshold_sq,
            std::vector<std::uint8_t>& mask) const;
  [[nodiscard]] double orb_score(bool homography, const cv::Matx33d& m_px,
                                 std::span<const cv::Point2f> p0,
                                 std::span<const cv::Point2f> p1) const;
  void draw_sample(int size, int* out);

  std::vector<cv::Point2d> n0_;
  std::vector<cv::Point2d> n1_;
  std::vector<std::uint8_t> mask_;
  std::vector<std::uint8_t> best_mask_;
  std::vector<std::uint8_t> h_mask_;  // the homography's inliers while F is fitted
  std::size_t n_ = 0;
  double scale_ = 1.0;  // pixels -> normalised units
  cv::Point2d centre_;
  std::uint64_t rng_ = 0;
};

}  // namespace fbpf::core::vision
