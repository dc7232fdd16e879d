#include "core/vision/two_view.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

namespace fbpf::core::vision {

namespace {

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

constexpr int kHomographySample = 4;
constexpr int kFundamentalSample = 8;
constexpr int kLocalOptimisationRounds = 4;
constexpr double kCollinearArea = 1e-4;  // normalised units²: twice a triangle's area
// ORB-SLAM's model selection (Initializer.cc): σ = 1 px, χ² thresholds for 1 and 2 DoF.
constexpr double kOrbSigmaPx = 1.0;
constexpr double kChi2OneDof = 3.841;
constexpr double kChi2TwoDof = 5.991;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double transfer_error_sq(const cv::Matx33d& h, const cv::Point2d& a, const cv::Point2d& b) {
  const double w = h(2, 0) * a.x + h(2, 1) * a.y + h(2, 2);
  if (!(std::abs(w) > 1e-12)) return std::numeric_limits<double>::infinity();
  const double x = (h(0, 0) * a.x + h(0, 1) * a.y + h(0, 2)) / w - b.x;
  const double y = (h(1, 0) * a.x + h(1, 1) * a.y + h(1, 2)) / w - b.y;
  return x * x + y * y;
}

double sampson_error_sq(const cv::Matx33d& f, const cv::Point2d& a, const cv::Point2d& b) {
  const double fa0 = f(0, 0) * a.x + f(0, 1) * a.y + f(0, 2);
  const double fa1 = f(1, 0) * a.x + f(1, 1) * a.y + f(1, 2);
  const double fa2 = f(2, 0) * a.x + f(2, 1) * a.y + f(2, 2);
  const double fb0 = f(0, 0) * b.x + f(1, 0) * b.y + f(2, 0);
  const double fb1 = f(0, 1) * b.x + f(1, 1) * b.y + f(2, 1);
  const double num = b.x * fa0 + b.y * fa1 + fa2;
  const double den = fa0 * fa0 + fa1 * fa1 + fb0 * fb0 + fb1 * fb1;
  if (!(den > 1e-30)) return std::numeric_limits<double>::infinity();
  return num * num / den;
}

bool collinear(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  return std::abs((b - a).cross(c - a)) < kCollinearArea;
}

// The 9-vector minimising |A h| for the accumulated normal matrix, as a 3x3 matrix.
cv::Matx33d smallest_eigenvector(const Mat9& ata) {
  const Eigen::SelfAdjointEigenSolver<Mat9> solver(ata);
  const Vec9 v = solver.eigenvectors().col(0);
  return cv::Matx33d(v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8));
}

cv::Matx33d enforce_rank2(const cv::Matx33d& f) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      m(r, c) = f(r, c);
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s = svd.singularValues();
  s(2) = 0.0;
  const Eigen::Matrix3d r2 = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      out(r, c) = r2(r, c);
  }
  return out;
}

void add_homography_rows(Mat9& ata, const cv::Point2d& a, const cv::Point2d& b) {
  Vec9 r1;
  Vec9 r2;
  r1 << a.x, a.y, 1.0, 0.0, 0.0, 0.0, -b.x * a.x, -b.x * a.y, -b.x;
  r2 << 0.0, 0.0, 0.0, a.x, a.y, 1.0, -b.y * a.x, -b.y * a.y, -b.y;
  ata.noalias() += r1 * r1.transpose();
  ata.noalias() += r2 * r2.transpose();
}

void add_fundamental_row(Mat9& ata, const cv::Point2d& a, const cv::Point2d& b) {
  Vec9 r;
  r << b.x * a.x, b.x * a.y, b.x, b.y * a.x, b.y * a.y, b.y, a.x, a.y, 1.0;
  ata.noalias() += r * r.transpose();
}

// The exact homography of 4 pairs (h33 = 1), or false when the system is singular.
bool solve_homography4(const cv::Point2d* a, const cv::Point2d* b, cv::Matx33d& h) {
  Eigen::Matrix<double, 8, 8> m;
  Eigen::Matrix<double, 8, 1> rhs;
  for (int i = 0; i < 4; ++i) {
    m.row(2 * i) << a[i].x, a[i].y, 1.0, 0.0, 0.0, 0.0, -a[i].x * b[i].x, -a[i].y * b[i].x;
    m.row(2 * i + 1) << 0.0, 0.0, 0.0, a[i].x, a[i].y, 1.0, -a[i].x * b[i].y, -a[i].y * b[i].y;
    rhs(2 * i) = b[i].x;
    rhs(2 * i + 1) = b[i].y;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(m);
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix<double, 8, 1> x = lu.solve(rhs);
  if (!x.allFinite()) return false;
  h = cv::Matx33d(x(0), x(1), x(2), x(3), x(4), x(5), x(6), x(7), 1.0);
  return true;
}

}  // namespace

TwoViewParams two_view_params(const TrackerConfig& c) {
  return {.model = c.model,
          .homography_solver = c.homography_solver,
          .homography_threshold_px = c.homography_threshold_px,
          .fundamental_threshold_px = c.fundamental_threshold_px,
          .confidence = c.ransac_confidence,
          .max_iterations = c.ransac_max_iterations,
          .auto_homography_ratio = c.auto_homography_ratio,
          .seed = c.ransac_seed};
}

void TwoViewEstimator::reserve(std::size_t max_points) {
  n0_.resize(max_points);
  n1_.resize(max_points);
  mask_.resize(max_points);
  best_mask_.resize(max_points);
  h_mask_.resize(max_points);
}

void TwoViewEstimator::normalise(std::span<const cv::Point2f> p0, std::span<const cv::Point2f> p1) {
  cv::Point2d sum(0.0, 0.0);
  for (std::size_t i = 0; i < n_; ++i) {
    sum += cv::Point2d(p0[i]) + cv::Point2d(p1[i]);
  }
  centre_ = sum * (0.5 / static_cast<double>(n_));
  double spread = 0.0;
  for (std::size_t i = 0; i < n_; ++i) {
    spread += cv::norm(cv::Point2d(p0[i]) - centre_) + cv::norm(cv::Point2d(p1[i]) - centre_);
  }
  spread /= 2.0 * static_cast<double>(n_);
  scale_ = spread > 1e-12 ? std::sqrt(2.0) / spread : 1.0;
  for (std::size_t i = 0; i < n_; ++i) {
    n0_[i] = (cv::Point2d(p0[i]) - centre_) * scale_;
    n1_[i] = (cv::Point2d(p1[i]) - centre_) * scale_;
  }
}

void TwoViewEstimator::draw_sample(int size, int* out) {
  for (int k = 0; k < size; ++k) {
    for (;;) {
      const int i = static_cast<int>(splitmix64(rng_) % n_);
      bool repeated = false;
      for (int j = 0; j < k; ++j)
        repeated = repeated || out[j] == i;
      if (!repeated) {
        out[k] = i;
        break;
      }
    }
  }
}

void TwoViewEstimator::score(bool homography, Hypothesis& h, double threshold_sq) {
  double cost = 0.0;
  int inliers = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    const double e =
        homography ? transfer_error_sq(h.m, n0_[i], n1_[i]) : sampson_error_sq(h.m, n0_[i], n1_[i]);
    if (e < threshold_sq) {
      cost += e;
      ++inliers;
    } else {
      cost += threshold_sq;
    }
  }
  h.cost = cost;
  h.inliers = inliers;
}

void TwoViewEstimator::mark(bool homography, const cv::Matx33d& m, double threshold_sq,
                            std::vector<std::uint8_t>& mask) const {
  for (std::size_t i = 0; i < n_; ++i) {
    const double e =
        homography ? transfer_error_sq(m, n0_[i], n1_[i]) : sampson_error_sq(m, n0_[i], n1_[i]);
    mask[i] = e < threshold_sq ? 1 : 0;
  }
}

bool TwoViewEstimator::refit(bool homography, const std::vector<std::uint8_t>& mask,
                             cv::Matx33d& out) const {
  Mat9 ata = Mat9::Zero();
  int count = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!mask[i]) continue;
    if (homography) {
      add_homography_rows(ata, n0_[i], n1_[i]);
    } else {
      add_fundamental_row(ata, n0_[i], n1_[i]);
    }
    ++count;
  }
  if (count < (homography ? kHomographySample : kFundamentalSample)) return false;
  cv::Matx33d m = smallest_eigenvector(ata);
  if (!homography) m = enforce_rank2(m);
  for (const double v : m.val) {
    if (!std::isfinite(v)) return false;
  }
  out = m;
  return true;
}

TwoViewEstimator::Hypothesis TwoViewEstimator::ransac(bool homography,
                                                      const TwoViewParams& params) {
  const int s = homography ? kHomographySample : kFundamentalSample;
  const double threshold_px =
      homography ? params.homography_threshold_px : params.fundamental_threshold_px;
  const double threshold_sq = threshold_px * scale_ * threshold_px * scale_;
  rng_ = params.seed;
  Hypothesis best;
  best.cost = std::numeric_limits<double>::infinity();
  int limit = params.max_iterations;
  int sample[kFundamentalSample];
  cv::Point2d a[kFundamentalSample];
  cv::Point2d b[kFundamentalSample];
  for (int it = 0; it < limit; ++it) {
    draw_sample(s, sample);
    for (int k = 0; k < s; ++k) {
      a[k] = n0_[static_cast<std::size_t>(sample[k])];
      b[k] = n1_[static_cast<std::size_t>(sample[k])];
    }
    Hypothesis h;
    if (homography) {
      if (collinear(a[0], a[1], a[2]) || collinear(a[0], a[1], a[3]) ||
          collinear(a[0], a[2], a[3]) || collinear(a[1], a[2], a[3]) ||
          collinear(b[0], b[1], b[2]) || collinear(b[0], b[1], b[3]) ||
          collinear(b[0], b[2], b[3]) || collinear(b[1], b[2], b[3])) {
        continue;
      }
      if (!solve_homography4(a, b, h.m)) continue;
    } else {
      Mat9 ata = Mat9::Zero();
      for (int k = 0; k < s; ++k)
        add_fundamental_row(ata, a[k], b[k]);
      h.m = enforce_rank2(smallest_eigenvector(ata));
    }
    score(homography, h, threshold_sq);
    if (!(h.cost < best.cost)) continue;
    best = h;
    // Local optimisation: refit on the consensus set while the cost drops.
    for (int round = 0; round < kLocalOptimisationRounds; ++round) {
      mark(homography, best.m, threshold_sq, mask_);
      Hypothesis refined;
      if (!refit(homography, mask_, refined.m)) break;
      score(homography, refined, threshold_sq);
      if (!(refined.cost < best.cost)) break;
      best = refined;
    }
    // Adaptive stop: enough samples for `confidence` of one all-inlier sample.
    const double w = static_cast<double>(best.inliers) / static_cast<double>(n_);
    const double p_good = std::pow(w, s);
    if (p_good >= 1.0 - 1e-12) {
      limit = std::min(limit, it + 1);
    } else if (p_good > 0.0) {
      const double needed = std::log(1.0 - params.confidence) / std::log(1.0 - p_good);
      if (needed < static_cast<double>(limit)) {
        limit = std::max(it + 1, static_cast<int>(std::ceil(needed)));
      }
    }
  }
  if (std::isfinite(best.cost)) {
    mark(homography, best.m, threshold_sq, best_mask_);
  }
  return best;
}

double TwoViewEstimator::orb_score(bool homography, const cv::Matx33d& m,
                                   std::span<const cv::Point2f> p0,
                                   std::span<const cv::Point2f> p1) const {
  const double inv_var = 1.0 / (kOrbSigmaPx * kOrbSigmaPx);
  double total = 0.0;
  if (homography) {
    const cv::Matx33d inv = m.inv();
    for (std::size_t i = 0; i < n_; ++i) {
      const cv::Point2d a(p0[i]);
      const cv::Point2d b(p1[i]);
      const double c1 = transfer_error_sq(m, a, b) * inv_var;
      const double c2 = transfer_error_sq(inv, b, a) * inv_var;
      if (c1 < kChi2TwoDof) total += kChi2TwoDof - c1;
      if (c2 < kChi2TwoDof) total += kChi2TwoDof - c2;
    }
    return total;
  }
  for (std::size_t i = 0; i < n_; ++i) {
    const cv::Vec3d a(static_cast<double>(p0[i].x), static_cast<double>(p0[i].y), 1.0);
    const cv::Vec3d b(static_cast<double>(p1[i].x), static_cast<double>(p1[i].y), 1.0);
    const cv::Vec3d l1 = m * a;      // epipolar line in image 1
    const cv::Vec3d l0 = m.t() * b;  // epipolar line in image 0
    const double num = b.dot(l1);
    const double d1 = l1[0] * l1[0] + l1[1] * l1[1];
    const double d0 = l0[0] * l0[0] + l0[1] * l0[1];
    if (d1 > 1e-30) {
      const double c = num * num / d1 * inv_var;
      if (c < kChi2OneDof) total += kChi2TwoDof - c;
    }
    if (d0 > 1e-30) {
      const double c = num * num / d0 * inv_var;
      if (c < kChi2OneDof) total += kChi2TwoDof - c;
    }
  }
  return total;
}

TwoViewFit TwoViewEstimator::fit(const TwoViewParams& params, std::span<const cv::Point2f> p0,
                                 std::span<const cv::Point2f> p1, std::span<std::uint8_t> inlier) {
  TwoViewFit out;
  out.homography_score_ratio = kNaN;
  const std::size_t n = std::min(p0.size(), p1.size());
  std::fill(inlier.begin(), inlier.end(), std::uint8_t{0});
  if (n > n0_.size()) return out;
  n_ = n;
  const bool want_h = params.model != InlierModel::kFundamental;
  const bool want_f = params.model != InlierModel::kHomography;

  if (params.model == InlierModel::kHomography &&
      params.homography_solver == HomographySolver::kOpenCvMagsac) {
    if (n < static_cast<std::size_t>(kHomographySample)) return out;
    const cv::Mat src(static_cast<int>(n), 1, CV_32FC2, const_cast<cv::Point2f*>(p0.data()));
    const cv::Mat dst(static_cast<int>(n), 1, CV_32FC2, const_cast<cv::Point2f*>(p1.data()));
    cv::Mat mask;
    const cv::Mat h = cv::findHomography(src, dst, cv::USAC_MAGSAC, params.homography_threshold_px,
                                         mask, params.max_iterations, params.confidence);
    if (h.empty() || mask.total() != n) return out;
    out.model = FittedModel::kHomography;
    out.matrix = cv::Matx33d(h);
    for (std::size_t i = 0; i < n; ++i) {
      inlier[i] = mask.at<std::uint8_t>(static_cast<int>(i)) ? 1 : 0;
      out.inliers += inlier[i];
    }
    return out;
  }

  const bool can_h = want_h && n >= static_cast<std::size_t>(kHomographySample);
  const bool can_f = want_f && n >= static_cast<std::size_t>(kFundamentalSample);
  if (!can_h && !can_f) return out;
  normalise(p0, p1);
  // T maps pixels to normalised units; H_px = T⁻¹ H T, F_px = Tᵀ F T.
  const cv::Matx33d t(scale_, 0.0, -scale_ * centre_.x, 0.0, scale_, -scale_ * centre_.y, 0.0, 0.0,
                      1.0);
  const cv::Matx33d t_inv(1.0 / scale_, 0.0, centre_.x, 0.0, 1.0 / scale_, centre_.y, 0.0, 0.0,
                          1.0);
  Hypothesis h;
  Hypothesis f;
  int h_inliers = 0;
  int f_inliers = 0;
  cv::Matx33d h_px;
  cv::Matx33d f_px;
  if (can_h) {
    h = ransac(true, params);
    if (std::isfinite(h.cost)) {
      h_px = t_inv * h.m * t;
      h_inliers = h.inliers;
      std::copy_n(best_mask_.begin(), n_, h_mask_.begin());
    }
  }
  if (can_f) {
    f = ransac(false, params);
    if (std::isfinite(f.cost)) {
      f_px = t.t() * f.m * t;
      f_inliers = f.inliers;
    }
  }
  bool use_h = can_h && std::isfinite(h.cost);
  const bool have_f = can_f && std::isfinite(f.cost);
  if (params.model == InlierModel::kAuto && use_h && have_f) {
    const double sh = orb_score(true, h_px, p0, p1);
    const double sf = orb_score(false, f_px, p0, p1);
    out.homography_score_ratio = sh + sf > 0.0 ? sh / (sh + sf) : 0.0;
    use_h = out.homography_score_ratio > params.auto_homography_ratio;
  } else if (!use_h && !have_f) {
    return out;
  }
  if (use_h) {
    out.model = FittedModel::kHomography;
    out.matrix = h_px;
    out.inliers = h_inliers;
    std::copy_n(h_mask_.begin(), n_, inlier.begin());
  } else {
    out.model = FittedModel::kFundamental;
    out.matrix = f_px;
    out.inliers = f_inliers;
    std::copy_n(best_mask_.begin(), n_, inlier.begin());
  }
  return out;
}

}  // namespace fbpf::core::vision
