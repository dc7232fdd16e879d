#include "core/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/common/enum_names.hpp"
#include "core/common/range_error.hpp"
#include "core/vision/corners.hpp"
#include "core/vision/lucas_kanade.hpp"
#include "core/vision/pyramid.hpp"
#include "core/vision/two_view.hpp"

namespace fbpf::core::vision {

namespace {

constexpr int kMaxFeatures = 2000;
constexpr int kDetectionBorderPx = 4;
// Pyramid levels above the base for the forward-backward check's backward track.
constexpr int kBackwardLevels = 1;
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

// Window height in field mode: rows are twice as far apart.
int window_height(const TrackerConfig& c) {
  return is_one_field(c.field) ? ((c.lk_window_px / 2) | 1) : c.lk_window_px;
}

struct Active {
  std::uint64_t id = 0;
  std::int32_t age_frames = 0;
  cv::Point2f track_px;  // in the tracked image (the field in field mode)
  cv::Point2f raw_px;    // frame pixels
  cv::Point2f undistorted_px;
  float strength = 0.0f;
};

}  // namespace

std::string_view to_string(FeaturePolicy p) {
  return enum_name(kFeaturePolicyNames, p);
}

std::string_view to_string(FeatureSelection s) {
  return enum_name(kFeatureSelectionNames, s);
}

std::string_view to_string(InlierModel m) {
  return enum_name(kInlierModelNames, m);
}

std::string_view to_string(HomographySolver s) {
  return enum_name(kHomographySolverNames, s);
}

std::string_view to_string(FittedModel m) {
  return enum_name(kFittedModelNames, m);
}

std::string_view to_string(FrameStatus s) {
  static constexpr std::array<const char*, 3> kNames{
      "ok", "wrong type (expected 8-bit single channel)", "wrong size"};
  return enum_name(kNames, s);
}

Expected<void> validate(const TrackerConfig& c) {
  // Closed intervals [min, max], and (min, max] or (min, max) where a bound is open.
  const auto in = [](double min, double max) { return Interval{.min = min, .max = max}; };
  const auto above = [](double min, double max) {
    return Interval{.min = min, .max = max, .min_open = true};
  };
  const auto count = [](int n) { return static_cast<double>(n); };
  for (auto ok : {
           check_range("max_features", c.max_features, in(1, kMaxFeatures)),
           check_range("quality_level", c.quality_level, above(0.0, 1.0)),
           check_range("min_eigen_floor", c.min_eigen_floor, in(0.0, 1e6)),
           check_range("min_distance_px", c.min_distance_px, in(0.0, 200.0)),
           check_range("grid_cols", c.grid_cols, in(1, 100)),
           check_range("grid_rows", c.grid_rows, in(1, 100)),
           check_range("refresh_every_frames", c.refresh_every_frames, in(1, 100000)),
           check_range("persistent_min_tracks", c.persistent_min_tracks,
                       in(0, count(c.max_features))),
           check_range("lk_window_px", c.lk_window_px, in(5, 61)),
           check_range("lk_levels", c.lk_levels, in(0, 6)),
           check_range("lk_max_iterations", c.lk_max_iterations, in(1, 100)),
           check_range("lk_epsilon_px", c.lk_epsilon_px, above(0.0, 10.0)),
           check_range("lk_min_eigen", c.lk_min_eigen, in(0.0, 1.0)),
           check_range("fb_max_error_px", c.fb_max_error_px, in(0.0, 100.0)),
           check_range("homography_threshold_px", c.homography_threshold_px, in(1e-3, 100.0)),
           check_range("fundamental_threshold_px", c.fundamental_threshold_px, in(1e-3, 100.0)),
           check_range("ransac_confidence", c.ransac_confidence,
                       {.min = 0.0, .max = 1.0, .min_open = true, .max_open = true}),
           check_range("ransac_max_iterations", c.ransac_max_iterations, in(1, 100000)),
           check_range("auto_homography_ratio", c.auto_homography_ratio, in(0.0, 1.0)),
       }) {
    if (!ok) return ok;
  }
  if (auto ok = validate(c.localization); !ok) {
    return make_error("localization." + ok.error().message, "localization." + ok.error().field);
  }
  if (c.lk_window_px % 2 == 0) {
    return make_error("lk_window_px: " + std::to_string(c.lk_window_px) + " must be odd",
                      "lk_window_px");
  }
  if (c.model != InlierModel::kHomography &&
      c.homography_solver == HomographySolver::kOpenCvMagsac) {
    return make_error("homography_solver: opencv_magsac applies to model = homography only",
                      "homography_solver");
  }
  if (c.field != Field::kProgressive && !is_one_field(c.field)) {
    return make_error(std::string("field: ") + to_string(c.field) +
                          ": the tracker reads whole frames (none) or one field (even, odd)",
                      "field");
  }
  return {};
}

struct Tracker::Impl {
  TrackerConfig config;
  CameraModel camera;
  ClockSource clock;
  cv::Size track_size;
  ImagePyramid pyramids[2];
  int current = 0;
  bool have_previous = false;
  LucasKanade lk;
  CornerDetector detector;
  TwoViewEstimator two_view;
  TwoViewParams two_view_params;

  std::vector<Active> active;
  std::vector<Active> next_active;
  std::vector<cv::Point2f> from;
  std::vector<cv::Point2f> to;
  std::vector<cv::Point2f> back;
  std::vector<std::uint8_t> ok;
  std::vector<std::uint8_t> ok_back;
  std::vector<int> survivors;  // indices into `active`
  std::vector<cv::Point2f> raw_frame;
  std::vector<cv::Point2f> u0;
  std::vector<cv::Point2f> u1;
  std::vector<std::uint8_t> inlier;
  std::vector<Corner> corners;
  std::vector<cv::Point2f> blocked;

  TrackResult result;
  std::uint64_t next_id = 1;
  std::uint64_t frame_index = 0;
  std::uint64_t rejected = 0;
  LowInlierRun low_run;

  explicit Impl(const CameraModel& model) : camera(model) {}

  cv::Point2f to_frame(cv::Point2f p) const {
    return {p.x, static_cast<float>(
                     CameraModel::field_to_frame_v(static_cast<double>(p.y), config.field))};
  }

  cv::Point2f undistort(cv::Point2f raw) const {
    const cv::Point2d u =
        camera.undistort_px(cv::Point2d(static_cast<double>(raw.x), static_cast<double>(raw.y)));
    return {static_cast<float>(u.x), static_cast<float>(u.y)};
  }

  void track(const ImagePyramid& prev, const ImagePyramid& cur);
  int detect(const ImagePyramid& cur, std::span<const cv::Point2f> avoid, int max_new);
  const TrackResult& process(const cv::Mat& frame, std::int64_t stamp_ns);
};

void Tracker::Impl::track(const ImagePyramid& prev, const ImagePyramid& cur) {
  const std::size_t n = active.size();
  from.resize(n);
  to.resize(n);
  ok.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    from[i] = active[i].track_px;
    to[i] = from[i];
  }
  lk.track(prev, cur, from, to, ok);
  survivors.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (ok[i]) survivors.push_back(static_cast<int>(i));
  }
  if (config.fb_max_error_px > 0.0) {
    // Backward from the forward results, started at where each track began (as VINS-Fusion's
    // check): two pyramid levels suffice from that guess, and a wrong forward match converges
    // back to a point away from the start. Compacted to the survivors.
    const std::size_t m = survivors.size();
    back.resize(m);
    ok_back.resize(m);
    u0.resize(m);  // scratch: the forward positions
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = static_cast<std::size_t>(survivors[k]);
      u0[k] = to[i];
      back[k] = from[i];
    }
    lk.track(cur, prev, std::span<const cv::Point2f>(u0.data(), m), back, ok_back, kBackwardLevels);
    const float gate_sq = static_cast<float>(config.fb_max_error_px * config.fb_max_error_px);
    std::size_t kept = 0;
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = static_cast<std::size_t>(survivors[k]);
      const cv::Point2f e = back[k] - from[i];
      if (ok_back[k] && e.dot(e) <= gate_sq) survivors[kept++] = survivors[k];
    }
    survivors.resize(kept);
  }
}

int Tracker::Impl::detect(const ImagePyramid& cur, std::span<const cv::Point2f> avoid,
                          int max_new) {
  if (max_new <= 0) return 0;
  detector.compute_strength(cur.level(0));
  corners.resize(static_cast<std::size_t>(max_new));
  return detector.select(avoid, max_new, corners);
}

const TrackResult& Tracker::Impl::process(const cv::Mat& frame, std::int64_t stamp_ns) {
  const std::int64_t t0 = clock.now();
  TrackResult& r = result;
  r.features.clear();
  r.stamp_ns = stamp_ns;
  r.tracked_count = r.lost_count = r.inlier_count = r.detected_count = 0;
  r.model = FittedModel::kNone;
  r.homography_score_ratio = std::numeric_limits<double>::quiet_NaN();
  r.times = {};
  if (frame.type() != CV_8UC1 || frame.dims != 2) {
    r.status = FrameStatus::kWrongType;
    ++rejected;
    return r;
  }
  cv::Mat view;
  if (frame.cols == track_size.width && frame.rows == track_size.height) {
    view = frame;
  } else if (is_one_field(config.field) && frame.cols == camera.width_px() &&
             frame.rows == camera.height_px() && frame.rows / 2 == track_size.height) {
    // One field of the woven frame: every other row, starting at the parity's row.
    const std::size_t offset = config.field == Field::kBottom ? frame.step[0] : 0;
    view = cv::Mat(track_size.height, track_size.width, CV_8UC1,
                   const_cast<std::uint8_t*>(frame.data) + offset, frame.step[0] * 2);
  } else {
    r.status = FrameStatus::kWrongSize;
    ++rejected;
    return r;
  }
  r.status = FrameStatus::kOk;
  r.frame_index = frame_index;

  ImagePyramid& cur = pyramids[current];
  const ImagePyramid& prev = pyramids[current ^ 1];
  cur.build(view);
  const std::int64_t t_pyramid = clock.now();
  r.times.pyramid_ns = t_pyramid - t0;

  const bool tested = have_previous;
  next_active.clear();
  blocked.clear();
  std::int64_t t_track = t_pyramid;
  std::int64_t t_model = t_pyramid;
  if (have_previous && !active.empty()) {
    track(prev, cur);
    t_track = clock.now();
    const std::size_t m = survivors.size();
    raw_frame.resize(m);
    u0.resize(m);
    u1.resize(m);
    inlier.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      const Active& a = active[static_cast<std::size_t>(survivors[k])];
      raw_frame[k] = to_frame(to[static_cast<std::size_t>(survivors[k])]);
      u0[k] = a.undistorted_px;
      u1[k] = undistort(raw_frame[k]);
    }
    const TwoViewFit fit = two_view.fit(two_view_params, u0, u1, inlier);
    r.model = fit.model;
    r.homography_score_ratio = fit.homography_score_ratio;
    r.tracked_count = static_cast<int>(m);
    r.lost_count = static_cast<int>(active.size() - m);
    r.inlier_count = fit.inliers;
    const bool keep_tracks = config.policy != FeaturePolicy::kPaper;
    for (std::size_t k = 0; k < m; ++k) {
      const Active& a = active[static_cast<std::size_t>(survivors[k])];
      TrackedFeature f;
      f.id = a.id;
      f.age_frames = a.age_frames + 1;
      f.inlier = inlier[k] != 0;
      f.raw_px = raw_frame[k];
      f.undistorted_px = u1[k];
      f.prev_raw_px = a.raw_px;
      f.strength = a.strength;
      r.features.push_back(f);
      if (keep_tracks && f.inlier) {
        next_active.push_back({a.id, f.age_frames, to[static_cast<std::size_t>(survivors[k])],
                               f.raw_px, f.undistorted_px, a.strength});
      }
    }
    t_model = clock.now();
  } else if (have_previous) {
    t_track = t_model = clock.now();
  }
  r.times.track_ns = t_track - t0;
  r.times.model_ns = t_model - t_track;

  // Which of this frame's corners start new tracks.
  int wanted = config.max_features;
  switch (config.policy) {
    case FeaturePolicy::kPaper:
      break;
    case FeaturePolicy::kRefresh:
      if (frame_index % static_cast<std::uint64_t>(config.refresh_every_frames) == 0) {
        next_active.clear();
      } else {
        wanted = config.max_features - static_cast<int>(next_active.size());
      }
      break;
    case FeaturePolicy::kPersistent:
      wanted =
          static_cast<int>(next_active.size()) < config.persistent_min_tracks || next_active.empty()
              ? config.max_features - static_cast<int>(next_active.size())
              : 0;
      break;
  }
  for (const Active& a : next_active)
    blocked.push_back(a.track_px);
  const int found = detect(cur, blocked, wanted);
  for (int k = 0; k < found; ++k) {
    const Corner& c = corners[static_cast<std::size_t>(k)];
    Active a;
    a.id = next_id++;
    a.age_frames = 0;
    a.track_px = cv::Point2f(c.x_px, c.y_px);
    a.raw_px = to_frame(a.track_px);
    a.undistorted_px = undistort(a.raw_px);
    a.strength = c.strength;
    next_active.push_back(a);
    TrackedFeature f;
    f.id = a.id;
    f.age_frames = 0;
    f.inlier = false;
    f.raw_px = a.raw_px;
    f.undistorted_px = a.undistorted_px;
    f.prev_raw_px = cv::Point2f(kNaNf, kNaNf);
    f.strength = c.strength;
    r.features.push_back(f);
  }
  r.detected_count = found;
  const std::int64_t t_end = clock.now();
  r.times.detect_ns = t_end - t_model;
  r.times.total_ns = t_end - t0;

  if (tested) {
    low_run.add(r.inlier_count);
  }
  r.low_inlier_frames = low_run.frames();
  r.lost = low_run.lost();

  std::swap(active, next_active);
  current ^= 1;
  have_previous = true;
  ++frame_index;
  return r;
}

Expected<Tracker> Tracker::create(const TrackerConfig& config, const CameraModel& camera,
                                  ClockSource clock) {
  if (auto ok = validate(config); !ok) {
    return Unexpected(ok.error());
  }
  auto impl = std::make_unique<Impl>(camera);
  Impl& s = *impl;
  s.config = config;
  s.low_run = LowInlierRun(config.localization);
  s.clock = clock;
  s.track_size = cv::Size(camera.width_px(),
                          is_one_field(config.field) ? camera.height_px() / 2 : camera.height_px());
  if (s.track_size.height < 1) {
    return make_error("field: the camera's image is too small to split into fields", "field");
  }
  LkParams lk{.window_width_px = config.lk_window_px,
              .window_height_px = window_height(config),
              .max_level = config.lk_levels,
              .max_iterations = config.lk_max_iterations,
              .epsilon_px = config.lk_epsilon_px,
              .min_eigen = config.lk_min_eigen};
  // No level smaller than the window (as cv::buildOpticalFlowPyramid).
  int levels = 0;
  cv::Size size = s.track_size;
  while (levels < config.lk_levels) {
    const cv::Size next((size.width + 1) / 2, (size.height + 1) / 2);
    if (next.width <= lk.window_width_px || next.height <= lk.window_height_px) break;
    size = next;
    ++levels;
  }
  lk.max_level = levels;
  s.lk.allocate(lk);
  for (ImagePyramid& p : s.pyramids) {
    p.allocate(s.track_size, levels, LucasKanade::border_px(lk));
  }
  const auto n = static_cast<std::size_t>(config.max_features);
  s.detector.allocate(s.track_size,
                      {.quality_level = config.quality_level,
                       .min_eigen_floor = config.min_eigen_floor,
                       .min_distance_px = config.min_distance_px,
                       .grid = config.selection == FeatureSelection::kGrid,
                       .grid_cols = config.grid_cols,
                       .grid_rows = config.grid_rows,
                       .border_px = kDetectionBorderPx},
                      config.max_features, config.max_features);
  s.two_view.reserve(n);
  s.two_view_params = two_view_params(config);
  for (auto* v : {&s.active, &s.next_active})
    v->reserve(n);
  for (auto* v : {&s.from, &s.to, &s.back, &s.raw_frame, &s.u0, &s.u1, &s.blocked}) {
    v->reserve(n);
  }
  for (auto* v : {&s.ok, &s.ok_back, &s.inlier})
    v->reserve(n);
  s.survivors.reserve(n);
  s.corners.reserve(n);
  s.result.features.reserve(2 * n);
  s.result.homography_score_ratio = std::numeric_limits<double>::quiet_NaN();
  return Tracker(std::move(impl));
}

Tracker::Tracker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;
Tracker::~Tracker() = default;

const TrackResult& Tracker::process(const cv::Mat& luma_8u, std::int64_t stamp_ns) {
  return impl_->process(luma_8u, stamp_ns);
}

void Tracker::reset() {
  impl_->active.clear();
  impl_->have_previous = false;
  impl_->frame_index = 0;
  impl_->low_run.reset();
}

const TrackResult& Tracker::result() const {
  return impl_->result;
}
const TrackerConfig& Tracker::config() const {
  return impl_->config;
}
const CameraModel& Tracker::camera() const {
  return impl_->camera;
}
std::uint64_t Tracker::frames_rejected() const {
  return impl_->rejected;
}

}  // namespace fbpf::core::vision
