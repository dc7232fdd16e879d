// Steady state allocates nothing: every policy, selection and model (with fbpf's solvers) runs
// frames under a counting malloc that wraps glibc's (operator new and OpenCV's allocations go
// through it), after two frames of warm-up.
#include <gtest/gtest.h>

#include "core/vision/tracker.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/unit/vision/render.hpp"

namespace fbpf::core::vision {
namespace {

const cv::Size kImage(720, 480);

struct Case {
  FeaturePolicy policy;
  FeatureSelection selection;
  InlierModel model;
  Field field;
};

TEST(TrackerAllocations, SteadyStateAllocatesNothing) {
  if (!test::malloc_counting()) {
    GTEST_SKIP() << "the counting allocator is off under sanitizers (they own malloc)";
  }
  const cv::Mat texture = test::make_texture(1024, 3);
  std::vector<cv::Mat> frames = test::render_sequence(texture, {}, 12, kImage, 2.0);
  frames.emplace_back(kImage, CV_8U, cv::Scalar(128));  // blank: nothing to track
  frames.push_back(frames[3]);                          // a jump: tracks lost
  frames.emplace_back(10, 10, CV_8U);                   // rejected
  const CameraModel camera = CameraModel::ideal(kImage.width, kImage.height);
  for (const Case c : {
           Case{FeaturePolicy::kPaper, FeatureSelection::kStrongest, InlierModel::kHomography,
                Field::kProgressive},
           Case{FeaturePolicy::kRefresh, FeatureSelection::kGrid, InlierModel::kFundamental,
                Field::kProgressive},
           Case{FeaturePolicy::kPersistent, FeatureSelection::kStrongest, InlierModel::kAuto,
                Field::kProgressive},
           Case{FeaturePolicy::kPaper, FeatureSelection::kGrid, InlierModel::kAuto, Field::kTop},
       }) {
    TrackerConfig config;
    config.policy = c.policy;
    config.selection = c.selection;
    config.model = c.model;
    config.field = c.field;
    config.refresh_every_frames = 3;
    auto tracker = Tracker::create(config, camera);
    ASSERT_TRUE(tracker.has_value());
    tracker->process(frames[0], 0);
    tracker->process(frames[1], 0);
    std::uint64_t allocations = 0;
    int inliers = 0;
    for (std::size_t k = 2; k < frames.size(); ++k) {
      const std::uint64_t before = test::malloc_count();
      const TrackResult& r = tracker->process(frames[k], static_cast<std::int64_t>(k));
      allocations += test::malloc_count() - before;
      inliers += r.inlier_count;
    }
    EXPECT_EQ(allocations, 0u) << to_string(c.policy) << " " << to_string(c.selection) << " "
                               << to_string(c.model);
    EXPECT_GT(inliers, 500);  // it really tracked
  }
  // The counter does count: a vector allocates.
  const std::uint64_t before = test::malloc_count();
  std::vector<int> v(1000);
  EXPECT_GT(test::malloc_count(), before);
}

}  // namespace
}  // namespace fbpf::core::vision
