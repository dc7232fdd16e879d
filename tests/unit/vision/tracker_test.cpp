#include "core/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tests/unit/vision/render.hpp"

namespace fbpf::core::vision {
namespace {

constexpr int kTexturePx = 2048;
const cv::Size kImage(720, 480);

const cv::Mat& texture() {
  static const cv::Mat t = test::make_texture(kTexturePx, 42);
  return t;
}

Tracker make_tracker(const TrackerConfig& config = {}, StageClock clock = {}) {
  auto t = Tracker::create(config, CameraModel::ideal(kImage.width, kImage.height), clock);
  EXPECT_TRUE(t.has_value()) << t.error().message;
  return std::move(*t);
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct SequenceStats {
  std::vector<double> errors_px;  // tracked inliers against the ground truth
  int min_inliers = 1 << 30;
  int max_inliers = 0;
  int frames_tested = 0;
};

SequenceStats run(Tracker& tracker, const std::vector<cv::Mat>& frames,
                  const std::vector<cv::Matx33d>& h) {
  SequenceStats s;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const TrackResult& r = tracker.process(frames[k], static_cast<std::int64_t>(k) * 33'000'000);
    EXPECT_EQ(r.status, FrameStatus::kOk);
    if (k == 0) continue;
    ++s.frames_tested;
    s.min_inliers = std::min(s.min_inliers, r.inlier_count);
    s.max_inliers = std::max(s.max_inliers, r.inlier_count);
    for (const TrackedFeature& f : r.features) {
      if (f.age_frames == 0 || !f.inlier) continue;
      const cv::Point2d truth = test::transfer(h[k - 1], h[k], cv::Point2d(f.prev_raw_px));
      s.errors_px.push_back(cv::norm(truth - cv::Point2d(f.raw_px)));
    }
  }
  return s;
}

TEST(Tracker, TexturedFloorTracksAccuratelyWithManyInliers) {
  std::vector<cv::Matx33d> h;
  const auto frames = test::render_sequence(texture(), {}, 12, kImage, 2.0, &h);
  Tracker tracker = make_tracker();
  const SequenceStats s = run(tracker, frames, h);
  ASSERT_FALSE(s.errors_px.empty());
  const double med = median(s.errors_px);
  std::printf("median error %.4f px, inliers %d..%d\n", med, s.min_inliers, s.max_inliers);
  EXPECT_LE(med, 0.3);
  EXPECT_GE(s.min_inliers, 80);
}

TEST(Tracker, BlankNoisyFloorReportsFewInliers) {
  std::vector<cv::Matx33d> h;
  const auto frames = test::render_sequence(test::make_blank(kTexturePx), {}, 8, kImage, 3.0, &h);
  Tracker tracker = make_tracker();
  const SequenceStats s = run(tracker, frames, h);
  std::printf("blank: inliers %d..%d\n", s.min_inliers, s.max_inliers);
  EXPECT_LT(s.max_inliers, 30);
  EXPECT_TRUE(tracker.result().lost);
}

}  // namespace
}  // namespace fbpf::core::vision
