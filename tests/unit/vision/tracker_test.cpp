#include "core/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/vision/corners.hpp"
#include "core/vision/lucas_kanade.hpp"
#include "core/vision/pyramid.hpp"
#include "core/vision/two_view.hpp"
#include "tests/unit/vision/render.hpp"

namespace fbpf::core::vision {
namespace {

constexpr int kTexturePx = 1024;
const cv::Size kImage(720, 480);

const cv::Mat& texture() {
  static const cv::Mat t = test::make_texture(kTexturePx, 42);
  return t;
}

// `n` frames of the test floor under the default motion with 2 DN of noise; their homographies
// into `h` when given (the ground truth test::transfer takes).
std::vector<cv::Mat> floor_frames(int n, std::vector<cv::Matx33d>* h = nullptr) {
  return test::render_sequence(texture(), {}, n, kImage, 2.0, h);
}

Tracker make_tracker(const TrackerConfig& config = {}, ClockSource clock = {}) {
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
  const auto frames = floor_frames(12, &h);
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

// The one localization rule: `frames` low frames in a row, reset by one good frame.
TEST(LocalizationRule, CountsConsecutiveLowFrames) {
  LowInlierRun run(LocalizationRule{.min_inliers = 30, .frames = 3});
  EXPECT_FALSE(run.add(29));
  EXPECT_FALSE(run.add(0));
  EXPECT_FALSE(run.add(30));  // at the threshold: not low, the run restarts
  EXPECT_EQ(run.frames(), 0);
  EXPECT_FALSE(run.add(10));
  EXPECT_FALSE(run.add(10));
  EXPECT_TRUE(run.add(10));
  EXPECT_EQ(run.frames(), 3);
  EXPECT_TRUE(run.add(5));
  run.reset();
  EXPECT_FALSE(run.lost());
  EXPECT_FALSE(validate(LocalizationRule{.min_inliers = 30, .frames = 0}));
  EXPECT_FALSE(validate(LocalizationRule{.min_inliers = -1, .frames = 3}));
  EXPECT_TRUE(validate(LocalizationRule{}));
}

TEST(Tracker, BlankFloorIsLostByTheRule) {
  std::vector<cv::Matx33d> h;
  const auto frames = test::render_sequence(test::make_blank(kTexturePx), {}, 8, kImage, 3.0, &h);
  TrackerConfig config;
  config.localization.frames = 100;  // longer than the sequence: never lost
  Tracker tracker = make_tracker(config);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    tracker.process(frames[i], static_cast<std::int64_t>(i));
  }
  EXPECT_FALSE(tracker.result().lost);
  EXPECT_EQ(tracker.result().low_inlier_frames, static_cast<int>(frames.size()) - 1);
}

TEST(Tracker, CornerStrengthIsOpenCvsMinEigenvalue) {
  const cv::Mat image =
      test::render(texture(), test::frame_homography(0, {}, kImage, kTexturePx), kImage, 2.0, 5);
  ImagePyramid pyramid;
  pyramid.allocate(kImage, 0, 38);
  pyramid.build(image);
  CornerDetector detector;
  detector.allocate(kImage, {}, 0, 100);
  detector.compute_strength(pyramid.level(0));
  cv::Mat expected;
  cv::cornerMinEigenVal(image, expected, 3, 3);
  double worst = 0.0;
  for (int y = 2; y < kImage.height - 2; ++y) {
    for (int x = 2; x < kImage.width - 2; ++x) {
      const double e = expected.at<float>(y, x);
      const double got = detector.strength().at<float>(y, x);
      worst = std::max(worst, std::abs(got - e) / (std::abs(e) + 1e-4));
    }
  }
  EXPECT_LT(worst, 1e-3);
}

// The AVX2 strength map is the portable one bit for bit, at widths that are and are not whole
// vectors.
TEST(Tracker, CornerStrengthSameWithAndWithoutAvx2) {
  for (const cv::Size size :
       {cv::Size(720, 480), cv::Size(103, 37), cv::Size(72, 20), cv::Size(61, 16)}) {
    SCOPED_TRACE(testing::Message() << size);
    cv::Mat image(size, CV_8UC1);
    cv::RNG rng(7);
    rng.fill(image, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
    ImagePyramid pyramid;
    pyramid.allocate(size, 0, 38);
    pyramid.build(image);
    CornerDetector fast;
    fast.allocate(size, {}, 0, 100);
    if (!fast.uses_avx2()) GTEST_SKIP() << "this CPU has no AVX2";
    CornerDetector portable;
    portable.allocate(size, {}, 0, 100);
    portable.disable_avx2();
    fast.compute_strength(pyramid.level(0));
    portable.compute_strength(pyramid.level(0));
    EXPECT_EQ(cv::norm(fast.strength(), portable.strength(), cv::NORM_INF), 0.0);
    EXPECT_EQ(fast.max_strength(), portable.max_strength());
    EXPECT_GT(fast.max_strength(), 0.0f);
  }
}

// Every pair of texel offsets gets four non-negative weights summing to 256 that interpolate:
// w01 + w11 = 256a and w10 + w11 = 256b rounded, w11 ≈ 256ab (from the rounded offsets).
TEST(LucasKanade, BilinearWeightsNeverWrap) {
  constexpr int kSteps = 2048;
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      const double a = static_cast<double>(i) / kSteps;
      const double b = static_cast<double>(j) / kSteps;
      const std::array<std::uint16_t, 4> w =
          bilinear_weights_q8(static_cast<float>(a), static_cast<float>(b));
      ASSERT_EQ(w[0] + w[1] + w[2] + w[3], 256) << a << ' ' << b;
      for (const std::uint16_t k : w) {
        ASSERT_LE(k, 256) << a << ' ' << b;  // a wrapped −1 reads 65535
      }
      ASSERT_NEAR(w[1] + w[3], 256.0 * a, 0.5 + 1e-9);
      ASSERT_NEAR(w[2] + w[3], 256.0 * b, 0.5 + 1e-9);
      ASSERT_NEAR(w[3], 256.0 * a * b, 1.5);
    }
  }
}

// The AVX2 window loops track every point to the same float as the portable ones, on both the
// full window and a field's half-height one.
TEST(Tracker, LucasKanadeSameWithAndWithoutAvx2) {
  const cv::Mat a =
      test::render(texture(), test::frame_homography(0, {}, kImage, kTexturePx), kImage, 2.0, 5);
  const cv::Mat b =
      test::render(texture(), test::frame_homography(1, {}, kImage, kTexturePx), kImage, 2.0, 6);
  for (const int window_height : {21, 11}) {
    const LkParams params{.window_width_px = 21, .window_height_px = window_height};
    ImagePyramid pa;
    ImagePyramid pb;
    pa.allocate(kImage, 3, LucasKanade::border_px(params));
    pb.allocate(kImage, 3, LucasKanade::border_px(params));
    pa.build(a);
    pb.build(b);
    LucasKanade fast;
    fast.allocate(params);
    if (!fast.uses_avx2()) GTEST_SKIP() << "this CPU has no AVX2";
    LucasKanade portable;
    portable.allocate(params);
    portable.disable_avx2();
    std::vector<cv::Point2f> from;
    from.reserve(300);
    cv::RNG rng(11);
    for (int i = 0; i < 300; ++i) {
      from.emplace_back(rng.uniform(-5.0f, static_cast<float>(kImage.width) + 5.0f),
                        rng.uniform(-5.0f, static_cast<float>(kImage.height) + 5.0f));
    }
    std::vector<cv::Point2f> to_fast = from;
    std::vector<cv::Point2f> to_portable = from;
    std::vector<std::uint8_t> ok_fast(from.size());
    std::vector<std::uint8_t> ok_portable(from.size());
    fast.track(pa, pb, from, to_fast, ok_fast);
    portable.track(pa, pb, from, to_portable, ok_portable);
    int tracked = 0;
    for (std::size_t i = 0; i < from.size(); ++i) {
      ASSERT_EQ(ok_fast[i], ok_portable[i]) << i;
      if (!ok_fast[i]) continue;
      ++tracked;
      ASSERT_EQ(to_fast[i].x, to_portable[i].x) << i;
      ASSERT_EQ(to_fast[i].y, to_portable[i].y) << i;
    }
    EXPECT_GT(tracked, 200);
  }
}

// Real LK tracks from the tracker on a rendered floor, with 20 % of them displaced 2-20 px.
struct Pairs {
  std::vector<cv::Point2f> p0, p1;
  std::vector<bool> outlier;
};

Pairs pairs_with_outliers(std::uint64_t seed) {
  const auto frames = floor_frames(6);
  TrackerConfig config;
  config.model = InlierModel::kHomography;
  Tracker tracker = make_tracker(config);
  Pairs pairs;
  cv::RNG rng(seed);
  for (const cv::Mat& frame : frames) {
    const TrackResult& r = tracker.process(frame, 0);
    for (const TrackedFeature& f : r.features) {
      if (f.age_frames == 0) continue;
      cv::Point2f cur = f.raw_px;
      const bool outlier = rng.uniform(0.0, 1.0) < 0.2;
      if (outlier) {
        const double angle = rng.uniform(0.0, 2.0 * CV_PI);
        const double length = rng.uniform(2.0, 20.0);
        cur += cv::Point2f(static_cast<float>(length * std::cos(angle)),
                           static_cast<float>(length * std::sin(angle)));
      }
      pairs.p0.push_back(f.prev_raw_px);
      pairs.p1.push_back(cur);
      pairs.outlier.push_back(outlier);
    }
  }
  return pairs;
}

struct OutlierScore {
  double accepted_outliers = 0.0;  // share of outliers marked inlier
  double kept_inliers = 0.0;       // share of true tracks marked inlier
};

OutlierScore score_model(const TrackerConfig& config, const Pairs& all) {
  TwoViewEstimator estimator(200);
  int outliers = 0, accepted = 0, inliers = 0, kept = 0;
  // One frame's worth (about 100 pairs) per fit, as the tracker does.
  for (std::size_t start = 0; start + 100 <= all.p0.size(); start += 100) {
    std::vector<std::uint8_t> mask(100);
    estimator.fit(two_view_params(config), std::span<const cv::Point2f>(all.p0.data() + start, 100),
                  std::span<const cv::Point2f>(all.p1.data() + start, 100), mask);
    for (std::size_t i = 0; i < 100; ++i) {
      if (all.outlier[start + i]) {
        ++outliers;
        accepted += mask[i];
      } else {
        ++inliers;
        kept += mask[i];
      }
    }
  }
  return {static_cast<double>(accepted) / outliers, static_cast<double>(kept) / inliers};
}

TEST(Tracker, DefaultModelRejectsInjectedOutliers) {
  const Pairs pairs = pairs_with_outliers(7);
  ASSERT_GE(pairs.p0.size(), 400u);
  TrackerConfig config;  // default: homography, fbpf's MSAC
  const OutlierScore h = score_model(config, pairs);
  config.homography_solver = HomographySolver::kOpenCvMagsac;
  const OutlierScore magsac = score_model(config, pairs);
  config.homography_solver = HomographySolver::kFbpf;
  config.model = InlierModel::kFundamental;
  const OutlierScore f = score_model(config, pairs);
  config.model = InlierModel::kAuto;
  const OutlierScore a = score_model(config, pairs);
  std::printf(
      "accepted outliers / kept inliers: H %.3f/%.3f MAGSAC %.3f/%.3f F %.3f/%.3f auto %.3f/%.3f\n",
      h.accepted_outliers, h.kept_inliers, magsac.accepted_outliers, magsac.kept_inliers,
      f.accepted_outliers, f.kept_inliers, a.accepted_outliers, a.kept_inliers);
  EXPECT_LE(h.accepted_outliers, 0.02);
  EXPECT_GE(h.kept_inliers, 0.98);
  EXPECT_LE(magsac.accepted_outliers, 0.02);
  EXPECT_GE(magsac.kept_inliers, 0.98);
  EXPECT_LE(a.accepted_outliers, 0.02);  // auto picks H on a floor
  // The paper's F lets many through on a plane (docs/vision.md §2.6).
  EXPECT_GT(f.accepted_outliers, h.accepted_outliers);
}

TEST(Tracker, AutoPicksHomographyOnAFloorAndFundamentalRuns) {
  const auto frames = floor_frames(4);
  for (InlierModel model : {InlierModel::kAuto, InlierModel::kFundamental}) {
    TrackerConfig config;
    config.model = model;
    Tracker tracker = make_tracker(config);
    for (const cv::Mat& f : frames)
      tracker.process(f, 0);
    const TrackResult& r = tracker.result();
    if (model == InlierModel::kAuto) {
      EXPECT_EQ(r.model, FittedModel::kHomography);
      EXPECT_GT(r.homography_score_ratio, 0.40);
    } else {
      EXPECT_EQ(r.model, FittedModel::kFundamental);
      EXPECT_TRUE(std::isnan(r.homography_score_ratio));
    }
    EXPECT_GE(r.inlier_count, 80);
  }
}

// Woven interlaced frames: even rows at time k, odd rows half a frame later.
TEST(Tracker, InterlacedFieldModeBeatsWovenFrames) {
  test::Motion motion;
  motion.shift_u_px = 10.0;  // 5 px per field
  motion.shift_v_px = -6.0;
  const int frames = 8;
  std::vector<cv::Mat> woven;
  std::vector<cv::Matx33d> h;
  for (int k = 0; k < frames; ++k) {
    test::Motion half = motion;
    const cv::Matx33d even = test::frame_homography(k, motion, kImage, kTexturePx);
    // Odd field: the same camera half a frame later (motion per frame halves at 2k+1 of half).
    half.shift_u_px /= 2.0;
    half.shift_v_px /= 2.0;
    half.rotation_rad /= 2.0;
    half.scale_per_frame = std::sqrt(half.scale_per_frame);
    half.tilt /= 2.0;
    const cv::Matx33d odd = test::frame_homography(2 * k + 1, half, kImage, kTexturePx);
    const cv::Mat a =
        test::render(texture(), even, kImage, 2.0, 10 + static_cast<std::uint64_t>(k));
    const cv::Mat b = test::render(texture(), odd, kImage, 2.0, 50 + static_cast<std::uint64_t>(k));
    cv::Mat w = a.clone();
    for (int y = 1; y < kImage.height; y += 2)
      b.row(y).copyTo(w.row(y));
    woven.push_back(w);
    h.push_back(even);
  }
  auto run_mode = [&](Field field) {
    TrackerConfig config;
    config.field = field;
    Tracker tracker = make_tracker(config);
    return run(tracker, woven, h);
  };
  const SequenceStats field = run_mode(Field::kTop);
  const SequenceStats frame = run_mode(Field::kProgressive);
  const double field_error = median(field.errors_px);
  const double frame_error = median(frame.errors_px);
  std::printf("interlaced: field %.3f px (%d..%d inliers), woven %.3f px (%d..%d)\n", field_error,
              field.min_inliers, field.max_inliers, frame_error, frame.min_inliers,
              frame.max_inliers);
  EXPECT_LE(field_error, 0.3);
  EXPECT_LT(field_error, frame_error);
  EXPECT_GE(field.min_inliers, 80);
}

TEST(Tracker, FieldModeTakesTheFieldItself) {
  const auto frames = floor_frames(3);
  TrackerConfig config;
  config.field = Field::kBottom;
  Tracker woven = make_tracker(config);
  Tracker fields = make_tracker(config);
  for (const cv::Mat& f : frames) {
    cv::Mat odd(kImage.height / 2, kImage.width, CV_8U);
    for (int y = 0; y < odd.rows; ++y)
      f.row(2 * y + 1).copyTo(odd.row(y));
    const TrackResult& a = woven.process(f, 0);
    const TrackResult& b = fields.process(odd, 0);
    ASSERT_EQ(a.status, FrameStatus::kOk);
    ASSERT_EQ(b.status, FrameStatus::kOk);
    ASSERT_EQ(a.features.size(), b.features.size());
    for (std::size_t i = 0; i < a.features.size(); ++i) {
      EXPECT_EQ(a.features[i].raw_px, b.features[i].raw_px);
      // Frame pixels: odd field rows sit on odd frame rows.
      if (a.features[i].age_frames == 0) {
        EXPECT_EQ(static_cast<int>(a.features[i].raw_px.y) % 2, 1);
      }
    }
  }
}

TEST(Tracker, PaperPolicyDetectsAFreshSetEveryFrame) {
  const auto frames = floor_frames(5);
  Tracker tracker = make_tracker();
  std::set<std::uint64_t> previous_new;
  std::uint64_t last_id = 0;
  for (const cv::Mat& f : frames) {
    const TrackResult& r = tracker.process(f, 0);
    std::set<std::uint64_t> fresh;
    for (const TrackedFeature& t : r.features) {
      if (t.age_frames == 0) {
        EXPECT_FALSE(t.inlier);
        EXPECT_GT(t.id, last_id);  // new ids
        fresh.insert(t.id);
      } else {
        EXPECT_EQ(t.age_frames, 1);
        EXPECT_TRUE(previous_new.contains(t.id));  // detected in the previous frame
      }
    }
    EXPECT_EQ(r.detected_count, 100);
    for (std::uint64_t id : fresh)
      last_id = std::max(last_id, id);
    previous_new = fresh;
  }
}

TEST(Tracker, PersistentAndRefreshPoliciesKeepTracks) {
  const auto frames = floor_frames(10);
  TrackerConfig persistent;
  persistent.policy = FeaturePolicy::kPersistent;
  Tracker p = make_tracker(persistent);
  TrackerConfig refresh;
  refresh.policy = FeaturePolicy::kRefresh;
  refresh.refresh_every_frames = 4;
  Tracker r = make_tracker(refresh);
  int oldest_p = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const TrackResult& a = p.process(frames[k], 0);
    for (const auto& f : a.features)
      oldest_p = std::max(oldest_p, f.age_frames);
    if (k > 0 && a.inlier_count >= persistent.persistent_min_tracks) {
      EXPECT_EQ(a.detected_count, 0);
    }
    const TrackResult& b = r.process(frames[k], 0);
    int oldest_r = 0;
    for (const auto& f : b.features)
      oldest_r = std::max(oldest_r, f.age_frames);
    EXPECT_LE(oldest_r, 4);
    EXPECT_EQ(oldest_r, k == 0 ? 0 : static_cast<int>((k - 1) % 4) + 1) << k;
    if (k % 4 == 0) {
      EXPECT_EQ(b.detected_count, 100);
    }
    EXPECT_LE(b.features.size(), 200u);
  }
  EXPECT_EQ(oldest_p, static_cast<int>(frames.size()) - 1);
}

TEST(Tracker, GridSelectionSpreadsFeaturesPastAStrongPatch) {
  // Weak texture everywhere, a strong patch in the top-left quarter.
  cv::Mat weak;
  test::make_texture(1024, 9).convertTo(weak, CV_8U, 0.35, 80);
  cv::Mat frame = test::render(weak, test::frame_homography(0, {}, kImage, 1024), kImage, 0.5, 3);
  const cv::Mat strong = test::render(texture(), cv::Matx33d::eye(), kImage, 0.0, 0);
  strong(cv::Rect(0, 0, 360, 240)).copyTo(frame(cv::Rect(0, 0, 360, 240)));
  auto in_patch_share = [&](FeatureSelection selection, std::set<int>* cells) {
    TrackerConfig config;
    config.selection = selection;
    Tracker tracker = make_tracker(config);
    const TrackResult& r = tracker.process(frame, 0);
    int inside = 0;
    for (const auto& f : r.features) {
      inside += f.raw_px.x < 360 && f.raw_px.y < 240 ? 1 : 0;
      if (cells)
        cells->insert(static_cast<int>(f.raw_px.y / 48) * 10 + static_cast<int>(f.raw_px.x / 72));
    }
    return static_cast<double>(inside) / static_cast<double>(r.features.size());
  };
  std::set<int> cells;
  const double strongest = in_patch_share(FeatureSelection::kStrongest, nullptr);
  const double grid = in_patch_share(FeatureSelection::kGrid, &cells);
  std::printf("share in the strong patch: strongest %.2f, grid %.2f (%zu cells)\n", strongest, grid,
              cells.size());
  EXPECT_GE(strongest, 0.95);
  EXPECT_LE(grid, 0.40);
  EXPECT_GE(cells.size(), 70u);
}

std::int64_t fake_clock(void* context) {
  auto* t = static_cast<std::int64_t*>(context);
  *t += 1000;
  return *t;
}

TEST(Tracker, StageTimesComeFromTheInjectedClock) {
  const auto frames = floor_frames(2);
  std::int64_t t = 0;
  Tracker tracker = make_tracker({}, {.now_ns = &fake_clock, .context = &t});
  tracker.process(frames[0], 0);
  const TrackResult& r = tracker.process(frames[1], 33);
  EXPECT_EQ(r.stamp_ns, 33);
  EXPECT_GT(r.times.pyramid_ns, 0);
  EXPECT_GE(r.times.track_ns, r.times.pyramid_ns);
  EXPECT_GT(r.times.model_ns, 0);
  EXPECT_GT(r.times.detect_ns, 0);
  EXPECT_EQ(r.times.total_ns, r.times.track_ns + r.times.model_ns + r.times.detect_ns);
  Tracker untimed = make_tracker();
  untimed.process(frames[0], 0);
  EXPECT_EQ(untimed.process(frames[1], 0).times.total_ns, 0);
}

TEST(Tracker, BadFramesAreRejectedAndCountedWithoutLosingState) {
  const auto frames = floor_frames(3);
  Tracker tracker = make_tracker();
  tracker.process(frames[0], 0);
  cv::Mat colour;
  cv::cvtColor(frames[1], colour, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(tracker.process(colour, 0).status, FrameStatus::kWrongType);
  EXPECT_EQ(tracker.process(cv::Mat(240, 360, CV_8U, cv::Scalar(0)), 0).status,
            FrameStatus::kWrongSize);
  EXPECT_EQ(tracker.process(cv::Mat(), 0).status, FrameStatus::kWrongType);
  EXPECT_EQ(tracker.result().features.size(), 0u);
  EXPECT_EQ(tracker.frames_rejected(), 3u);
  const TrackResult& r = tracker.process(frames[1], 0);
  EXPECT_EQ(r.status, FrameStatus::kOk);
  EXPECT_EQ(r.frame_index, 1u);
  EXPECT_GE(r.inlier_count, 80);
  tracker.reset();
  EXPECT_EQ(tracker.process(frames[2], 0).inlier_count, 0);
}

TEST(Tracker, ResultsAreReproducible) {
  const auto frames = floor_frames(4);
  Tracker a = make_tracker();
  Tracker b = make_tracker();
  for (const cv::Mat& f : frames) {
    const TrackResult& ra = a.process(f, 0);
    const TrackResult& rb = b.process(f, 0);
    ASSERT_EQ(ra.features.size(), rb.features.size());
    for (std::size_t i = 0; i < ra.features.size(); ++i) {
      EXPECT_EQ(ra.features[i].id, rb.features[i].id);
      EXPECT_EQ(ra.features[i].raw_px, rb.features[i].raw_px);
      EXPECT_EQ(ra.features[i].inlier, rb.features[i].inlier);
    }
  }
}

TEST(Tracker, ConfigurationIsValidated) {
  auto field_of = [](TrackerConfig c) {
    const auto r = validate(c);
    return r ? std::string() : r.error().field;
  };
  TrackerConfig c;
  EXPECT_EQ(field_of(c), "");
  c.lk_window_px = 20;
  EXPECT_EQ(field_of(c), "lk_window_px");
  c = {};
  c.persistent_min_tracks = 101;
  EXPECT_EQ(field_of(c), "persistent_min_tracks");
  c = {};
  c.model = InlierModel::kFundamental;
  c.homography_solver = HomographySolver::kOpenCvMagsac;
  EXPECT_EQ(field_of(c), "homography_solver");
  c = {};
  c.ransac_confidence = 1.0;
  EXPECT_EQ(field_of(c), "ransac_confidence");
  c = {};
  c.max_features = 0;
  EXPECT_FALSE(Tracker::create(c, CameraModel::ideal(720, 480)).has_value());
}

}  // namespace
}  // namespace fbpf::core::vision
