// One closed-loop trial of the paper's experiment in the simulated world, in lockstep on
// simulated time: the quadrotor's dynamics at 1 kHz, motion capture at 120 Hz (noise, latency),
// the camera at 30 Hz (the renderer), the real tracker (core/vision) on every frame, and the
// real flight controller (core/control, with the potential field of core/fbpf) at 100 Hz.
// Every setpoint flies through the wire: the controller's setpoint is encoded to CRTP packets by
// the daemon's adapter (core/adapters/setpoint_packets.hpp), read by the firmware model
// (core/sim/crazyflie_firmware.hpp) as the Crazyflie reads them, and only the firmware's
// setpoint drives the vehicle. Motion capture and vision reach the controller through the
// daemon's adapters too (core/adapters/pose_input.hpp, vision_input.hpp).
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

#include "core/common/clock_source.hpp"
#include "core/common/expected.hpp"
#include "core/control/params.hpp"
#include "core/fbpf/params.hpp"
#include "core/proto/crtp/packet.hpp"
#include "core/sim/arena.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/crazyflie_firmware.hpp"
#include "core/sim/floor_map.hpp"
#include "core/sim/mocap.hpp"
#include "core/sim/quadrotor.hpp"
#include "core/vision/camera_model.hpp"
#include "core/vision/localization.hpp"
#include "core/vision/tracker.hpp"

namespace fbpf::core::sim {

// Sees every uplink packet before the firmware reads it, and may change it (a test flips a sign
// on the wire with it; a tool could record the uplink). None by default.
struct UplinkTap {
  void (*on_packet)(void* context, proto::crtp::Packet& packet) = nullptr;
  void* context = nullptr;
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
  // The one "localization lost" rule of the trial: run_trial gives it to the tracker and the
  // controller (it replaces tracker.localization and control.failsafe.localization), and the
  // metrics judge `localized` by it over the navigation frames.
  vision::LocalizationRule localization;
  double stall_vbar = 0.15;          // |v̄| below this while navigating counts as stalled
  double reversal_speed_mps = 0.02;  // hysteresis of the reversal count
  bool record_frames = true;         // keep a TrialSample per navigation frame
  FirmwareOptions firmware;          // the simulated Crazyflie's protocol version
  UplinkTap uplink;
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
  bool localized = false;  // no loss by the localization rule while navigating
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
  FirmwareCounts link;  // the uplink packets the simulated firmware read, by kind
  std::vector<TrialSample> samples;
  TrialTiming timing;
};

// `clock` times TrialTiming (no clock: zeros). Fails when the setup is incomplete or a component
// rejects its parameters.
[[nodiscard]] Expected<TrialResult> run_trial(const TrialSetup& setup, const TrialInput& input,
                                              const ClockSource& clock = {});

}  // namespace fbpf::core::sim
