// One closed-loop trial of the paper's experiment in the simulated world, in lockstep on
// simulated time: the quadrotor's dynamics at 1 kHz, motion capture at 120 Hz (noise, latency),
// the camera at 30 Hz (the renderer), the real tracker (core/vision) on every frame, and the
// real flight controller (core/control, with the potential field of core/fbpf) at 100 Hz.
// The vehicle starts on the floor at the start; the controller arms, takes off to the arena's
// flight height, hovers, then is sent to the goal. The camera is rendered and tracked from the
// hover on (nothing reads vision before navigation; the take-off frames would only cost time).
// The trial ends when the goal is reached, navigation ends otherwise, or the navigation time
// runs out.
//
// Deterministic: the same setup and TrialInput give the same result, bit for bit (every random
// draw comes from the input's seed; core reads no clock).
// Thread context: reentrant; run_trial() builds its own renderer, tracker, controller and
// vehicle. The FloorMap and the RenderGeometry are only read, so trials may run in parallel
// threads on one map and one geometry.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/common/expected.hpp"
#include "core/control/params.hpp"
#include "core/fbpf/params.hpp"
#include "core/sim/arena.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/floor_map.hpp"
#include "core/sim/mocap.hpp"
#include "core/sim/quadrotor.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/tracker.hpp"

namespace fbpf::core::sim {

// "Localization kept", as ORB-SLAM declares a loss: the trial loses localization when, while
// navigating, `frames` or more consecutive camera frames have fewer than `inliers` inliers.
struct LossRule {
  int inliers = 30;
  int frames = 3;
};

struct TrialSetup {
  const Arena* arena = nullptr;     // required
  const FloorMap* floor = nullptr;  // required, built from `arena`
  // The tracker's camera model, from the calibration file; the renderer uses the same lens.
  vision::CameraParams camera;
  PhotometricOptions photometric;
  // The renderer's tables for `camera` and `photometric` (RenderGeometry::create), built once
  // and shared by every trial of an experiment; when empty, each trial builds its own.
  std::shared_ptr<const RenderGeometry> render_geometry;
  QuadrotorParams vehicle;
  MocapOptions mocap;
  vision::TrackerConfig tracker;
  control::ControlParams control;
  pf::FieldParams field;
  double camera_rate_hz = 30.0;
  double control_rate_hz = 100.0;
  // Capture to the tracker's result reaching the controller (frame transfer + processing).
  std::int64_t vision_latency_ns = 20'000'000;
  double hover_before_goal_s = 0.5;
  double takeoff_timeout_s = 15.0;
  double timeout_s = 60.0;  // navigation time limit
  LossRule loss;
  double stall_vbar = 0.15;          // |v̄| below this while navigating counts as stalled
  double reversal_speed_mps = 0.02;  // hysteresis of the reversal count
  bool record_frames = true;         // keep a TrialSample per navigation frame
};

struct TrialInput {
  std::uint64_t seed = 1;
  Vec2 start_offset_m = Vec2::Zero();  // from the arena's start
  double yaw_offset_rad = 0.0;
};

// One camera frame while navigating.
struct TrialSample {
  double t_s = 0.0;                // since navigation started
  Vec3 position_m = Vec3::Zero();  // true position
  int inliers = 0;
  double vbar = 0.0;    // |v̄| of the controller's blend at that time
  double lambda = 0.0;  // λ used
};

struct TrialMetrics {
  bool reached = false;    // inside the goal radius before the timeout
  bool localized = false;  // no loss by the LossRule while navigating
  int min_inliers = 0;     // over navigation frames
  double mean_inliers = 0.0;
  double time_s = 0.0;            // navigation time (to the goal, or until the trial ended)
  double path_m = 0.0;            // horizontal path length while navigating
  double stall_s = 0.0;           // navigation time with |v̄| < stall_vbar
  int reversals = 0;              // sign changes of the commanded velocity along the goal direction
  int lost_frames = 0;            // navigation frames under the inlier threshold
  double final_distance_m = 0.0;  // to the goal at the end
  std::string end;  // why the trial ended: "goal", "timeout", or the controller's reason
};

// Cost of the trial's parts on the caller's clock (zero without a clock).
struct TrialTiming {
  std::int64_t render_ns = 0;
  std::int64_t track_ns = 0;
  std::int64_t control_ns = 0;
  std::int64_t total_ns = 0;
  int frames = 0;
  double sim_s = 0.0;  // simulated time, take-off included
};

struct TrialResult {
  TrialMetrics metrics;
  std::vector<TrialSample> samples;
  TrialTiming timing;
};

// A CLOCK_MONOTONIC source for TrialTiming, or none.
struct TrialClock {
  std::int64_t (*now_ns)(void* context) = nullptr;
  void* context = nullptr;
};

// Fails when the setup is incomplete or a component rejects its parameters.
[[nodiscard]] Expected<TrialResult> run_trial(const TrialSetup& setup, const TrialInput& input,
                                              const TrialClock& clock = {});

}  // namespace fbpf::core::sim
