// The vision front end's feature tracker: Shi-Tomasi corners above a relative quality level and
// an absolute strength floor, pyramidal Lucas-Kanade between consecutive frames with a
// forward-backward check, and a robust two-view inlier test (homography by default: the floor
// is one plane; the paper's fundamental matrix; or both, chosen by score).
//
// Every frame's image pyramid (with gradients) is built once and is reused as the next frame's
// previous pyramid. All buffers are sized in create(): in steady state process() allocates
// nothing (tests/unit/vision/tracker_alloc_test.cpp proves it with a counting allocator).
//
// Stage times: core reads no clock. The caller passes a ClockSource (a function pointer and a
// context); the tracker calls it at stage boundaries. Without one every time is 0.
//
// Thread context: a Tracker is thread-bound: one thread (the vision thread) calls process();
// results stay valid until the next process() or reset() on that thread.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "core/common/clock_source.hpp"
#include "core/common/expected.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/localization.hpp"

namespace fbpf::core::vision {

// Which features are tracked from one frame into the next.
enum class FeaturePolicy : std::uint8_t {
  // The paper: a fresh set of the N strongest is detected on every frame and tracked into the
  // next one, where the inlier test classifies it (docs/experiment.md: long tracks feed the
  // field with features from where the vehicle came from).
  kPaper,
  // A fresh set every `refresh_every_frames`; in between surviving tracks continue and are
  // topped up to N away from existing tracks.
  kRefresh,
  // Long tracks; new corners are added only where tracks are missing, and only when fewer than
  // `persistent_min_tracks` survive.
  kPersistent,
};

// How the N corners are chosen among those above the thresholds.
enum class FeatureSelection : std::uint8_t {
  kStrongest,  // the paper: the N globally strongest (min_distance apart)
  kGrid,       // the strongest corner of each grid cell above the absolute floor
};

// The inlier test asked for.
enum class InlierModel : std::uint8_t {
  kFundamental,  // the paper: 8-point model in RANSAC, Sampson distance
  kHomography,   // the default: the floor is one plane
  kAuto,         // fit both, choose as ORB-SLAM does: homography when S_H/(S_H+S_F) > ratio
};

// The homography's robust estimator.
enum class HomographySolver : std::uint8_t {
  // fbpf's own allocation-free MSAC with local optimisation (iteratively refitted on the
  // consensus set), deterministic seed. Default.
  kFbpf,
  // cv::findHomography(USAC_MAGSAC): OpenCV's MAGSAC++. Allocates inside OpenCV on every frame;
  // for comparison only.
  kOpenCvMagsac,
};

// The model the inlier test used for a frame.
enum class FittedModel : std::uint8_t { kNone, kFundamental, kHomography };

// Each enumeration's names in its order: to_string() and the configuration file's values.
inline constexpr std::array<const char*, 3> kFeaturePolicyNames{"paper", "refresh", "persistent"};
inline constexpr std::array<const char*, 2> kFeatureSelectionNames{"strongest", "grid"};
inline constexpr std::array<const char*, 3> kInlierModelNames{"fundamental", "homography", "auto"};
inline constexpr std::array<const char*, 2> kHomographySolverNames{"fbpf", "opencv_magsac"};
inline constexpr std::array<const char*, 3> kFittedModelNames{"none", "fundamental", "homography"};

[[nodiscard]] std::string_view to_string(FeaturePolicy policy);
[[nodiscard]] std::string_view to_string(FeatureSelection selection);
[[nodiscard]] std::string_view to_string(InlierModel model);
[[nodiscard]] std::string_view to_string(HomographySolver solver);
[[nodiscard]] std::string_view to_string(FittedModel model);  // "none", "fundamental", ...

struct TrackerConfig {
  // --- detection (Shi-Tomasi: min eigenvalue of the 3x3 gradient matrix, Sobel 3x3, in the
  // units of cv::cornerMinEigenVal on 8-bit images) ---
  int max_features = 100;          // N, [1, 2000]
  double quality_level = 0.01;     // relative to the frame's strongest corner, (0, 1]
  double min_eigen_floor = 0.002;  // absolute floor (blank noisy floor ≈ 0.0005), >= 0
  double min_distance_px = 10.0;   // between corners, [0, 200]
  FeatureSelection selection = FeatureSelection::kStrongest;
  int grid_cols = 10;  // kGrid: cells across, [1, 100]
  int grid_rows = 10;  // kGrid: cells down, [1, 100]
  // --- feature policy ---
  FeaturePolicy policy = FeaturePolicy::kPaper;
  int refresh_every_frames = 10;   // kRefresh: K, [1, 100000]
  int persistent_min_tracks = 80;  // kPersistent: top up below this count, [0, max_features]
  // --- pyramidal Lucas-Kanade ---
  int lk_window_px = 21;         // odd, [5, 61]; in field mode the height is (w/2) | 1
  int lk_levels = 3;             // pyramid levels above the base (OpenCV's maxLevel), [0, 6]
  int lk_max_iterations = 30;    // per level, [1, 100]
  double lk_epsilon_px = 0.01;   // stop when the update is below this, (0, 10]
  double lk_min_eigen = 1e-4;    // OpenCV's minEigThreshold (per window pixel), >= 0
  double fb_max_error_px = 0.5;  // forward-backward gate; 0 switches the check off, >= 0
  // --- inlier test ---
  InlierModel model = InlierModel::kHomography;
  HomographySolver homography_solver = HomographySolver::kFbpf;
  double homography_threshold_px = 1.5;   // transfer error in undistorted px, > 0
  double fundamental_threshold_px = 1.0;  // Sampson distance in undistorted px, > 0
  double ransac_confidence = 0.995;       // (0, 1)
  int ransac_max_iterations = 1000;       // [1, 100000]
  double auto_homography_ratio = 0.40;    // kAuto: R_H above this picks H (ORB-SLAM), [0, 1]
  std::uint64_t ransac_seed = 0x5eed;     // the samples are reproducible frame by frame
  // --- interlaced video ---
  // kTop / kBottom: track one field (configuration "even" / "odd"). process() then takes
  // either the woven frame (camera height) and reads that field's rows, or the field itself
  // (camera height / 2). Positions in the result are frame pixels either way. kProgressive
  // ("none"): whole frames. No other field.
  Field field = Field::kProgressive;
  // --- loss signal (TrackResult::lost): the one localization rule ---
  LocalizationRule localization;
};

// Checks every knob's range and the combinations (refresh/persistent counts); the error's
// field names the knob ("lk_window_px").
[[nodiscard]] Expected<void> validate(const TrackerConfig& config);

struct TrackedFeature {
  std::uint64_t id = 0;  // unique within a Tracker's life; ids start at 1
  // Frames since detection: 0 = detected in this frame (not yet tested), 1 = tracked into this
  // frame from the previous one, and so on.
  std::int32_t age_frames = 0;
  bool inlier = false;  // passed LK, the forward-backward check and the inlier test this frame
  cv::Point2f raw_px;   // in this frame, raw (distorted) frame pixels
  cv::Point2f undistorted_px;  // the same point, undistorted (CameraModel::undistort_px)
  // Where the feature was in the previous frame (raw frame pixels); NaN when age_frames == 0.
  cv::Point2f prev_raw_px;
  float strength = 0.0f;  // min eigenvalue at detection (cornerMinEigenVal units)
};

// Each stage's duration from the ClockSource (CLOCK_MONOTONIC, called on the tracker's thread),
// nanoseconds; 0 without a clock.
struct StageTimes {
  std::int64_t pyramid_ns = 0;  // building this frame's pyramid and gradients (part of track)
  std::int64_t track_ns = 0;    // pyramid + LK forward + backward
  std::int64_t model_ns = 0;    // undistortion + inlier test
  std::int64_t detect_ns = 0;   // Shi-Tomasi and selection
  std::int64_t total_ns = 0;
};

enum class FrameStatus : std::uint8_t {
  kOk,
  kWrongType,  // not CV_8UC1
  kWrongSize,  // neither the camera's size nor (field mode) its field's size
};

[[nodiscard]] std::string_view to_string(FrameStatus status);

struct TrackResult {
  FrameStatus status = FrameStatus::kOk;
  std::int64_t stamp_ns = 0;
  std::uint64_t frame_index = 0;  // 0 for the first frame processed since create()/reset()
  // Tracked features first (age >= 1, in the order of the previous frame's list), then the
  // features detected in this frame (age 0, inlier false). Capacity is fixed in create().
  std::vector<TrackedFeature> features;
  int tracked_count = 0;   // tracked into this frame: passed LK and the forward-backward check
  int lost_count = 0;      // previous features that failed LK or the forward-backward check
  int inlier_count = 0;    // tracked features that passed the inlier test
  int detected_count = 0;  // new features detected in this frame
  FittedModel model = FittedModel::kNone;  // kNone when too few tracks for any model
  // kAuto: S_H / (S_H + S_F) of this frame; otherwise NaN.
  double homography_score_ratio = 0.0;
  // Consecutive frames (this one included) with inlier_count < localization.min_inliers, and
  // whether that reached localization.frames. The first frame has no tracks and does not count.
  int low_inlier_frames = 0;
  bool lost = false;
  StageTimes times;
};

class Tracker {
 public:
  // Sizes every buffer for `camera`'s image (or its field). Errors: invalid config.
  [[nodiscard]] static Expected<Tracker> create(const TrackerConfig& config,
                                                const CameraModel& camera, ClockSource clock = {});
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;
  ~Tracker();

  // Tracks the previous frame's features into `luma_8u` (CV_8UC1, the camera's size or, in
  // field mode, its field's size; any step), classifies them, then detects this frame's new
  // features. A frame of the wrong type or size is rejected (status set, counted, state kept).
  // No allocation, no exception, no clock read other than the ClockSource.
  const TrackResult& process(const cv::Mat& luma_8u, std::int64_t stamp_ns);

  // Forgets every track (the next frame is a first frame). Ids keep counting.
  void reset();

  [[nodiscard]] const TrackResult& result() const;
  [[nodiscard]] const TrackerConfig& config() const;
  [[nodiscard]] const CameraModel& camera() const;
  // Frames rejected by process() (wrong type or size) since create().
  [[nodiscard]] std::uint64_t frames_rejected() const;

 private:
  struct Impl;
  explicit Tracker(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbpf::core::vision
