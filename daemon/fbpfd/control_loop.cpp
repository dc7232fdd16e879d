// fbpfd's two RT pipelines (daemon/fbpfd/daemon_state.hpp): the vision thread (newest frame →
// tracker → vision cell) and the control thread (100 Hz on absolute time: pose, vision and one
// command → the flight controller → setpoint and external pose to the radio thread). Neither
// allocates, locks or logs after start-up; the only blocking calls are the frame wait and the
// loop's clock_nanosleep.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>

#include "core/adapters/pose_input.hpp"
#include "core/adapters/setpoint_packets.hpp"
#include "core/adapters/vision_input.hpp"
#include "core/proto/crtp/localization.hpp"
#include "daemon/fbpfd/daemon_state.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::daemon {

namespace {

namespace platform = drivers::platform;

constexpr std::int64_t kFrameWaitNs =
    100'000'000;  // how long stop() may wait for the vision thread
constexpr std::int64_t kNoCameraSleepNs = 20'000'000;

void copy3(const Eigen::Vector3d& v, double (&out)[3]) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

void copy2(const Eigen::Vector2d& v, double (&out)[2]) {
  out[0] = v.x();
  out[1] = v.y();
}

// The control thread's private state between ticks.
struct ControlLocal {
  std::uint64_t pose_generation = 0;
  std::uint64_t vision_generation = 0;
  core::MocapPose pose_raw;
  control::PoseInput pose;
  bool vision_valid = false;
  control::VisionInput vision;
  NavigationRecord navigation;
  core::vision::LowInlierRun low_run;
  Eigen::Vector2d last_xy = Eigen::Vector2d::Zero();
  bool land_sent = false;
  std::uint64_t commands = 0;
  std::uint64_t step_events_dropped = 0;
  VehicleTelemetry vehicle;  // the newest the log thread decoded
  control::VehicleInput vehicle_input;
};

double wrap_pi(double a_rad) {
  const double r = std::remainder(a_rad, 2.0 * std::numbers::pi);
  return r <= -std::numbers::pi ? r + 2.0 * std::numbers::pi : r;
}

// The vehicle's battery and the link's liveness for the controller (core/control VehicleInput).
void vehicle_input(DaemonCore& d, ControlLocal& c) {
  d.vehicle_cell.read(c.vehicle);  // keeps the last value when the writer is mid-store
  control::VehicleInput& v = c.vehicle_input;
  v.has_battery = c.vehicle.t_ns != 0 && c.vehicle.battery;
  v.battery_stamp_ns = c.vehicle.t_ns;
  v.battery_v = c.vehicle.vbat_v;
  v.pm_state = c.vehicle.pm_state;
  drivers::radio::RadioWorker* radio = d.radio_ptr.load(std::memory_order_acquire);
  v.has_link = radio != nullptr;
  v.link_alive_ns = radio != nullptr ? radio->status().alive_ns : 0;
}

void note_navigation(ControlLocal& c, const control::StepOutput& out,
                     const control::Command& command, std::int64_t t_ns, bool new_vision,
                     std::int32_t inliers) {
  NavigationRecord& n = c.navigation;
  for (const control::Event& e : out.events) {
    if (e.kind == control::EventKind::kCommandAccepted &&
        e.command == control::CommandKind::kGoTo) {
      n = NavigationRecord{};
      n.started = true;
      n.active = true;
      n.localized = true;
      n.start_ns = t_ns;
      if (command.kind == control::CommandKind::kGoTo && command.id == e.command_id) {
        n.goal_xy_m[0] = command.goal_xy_m.x();
        n.goal_xy_m[1] = command.goal_xy_m.y();
      }
      n.min_inliers = std::numeric_limits<std::int32_t>::max();
      c.low_run.reset();
      c.last_xy = out.telemetry.position_m.head<2>();
    } else if (n.active && e.kind == control::EventKind::kGoalReached) {
      n.reached = true;
      n.active = false;
      n.end = "goal";
      n.end_ns = t_ns;
    } else if (n.active && e.kind == control::EventKind::kStateChanged &&
               e.from == control::FlightState::kNavigating &&
               e.to != control::FlightState::kNavigating) {
      n.active = false;
      n.end = control::to_string(e.reason);
      n.end_ns = t_ns;
    }
  }
  if (!n.active) {
    return;
  }
  if (new_vision) {
    ++n.frames;
    n.min_inliers = std::min(n.min_inliers, inliers);
    if (c.low_run.add(inliers)) {
      n.localized = false;
    }
    n.lost_frames += c.low_run.frames() > 0 ? 1 : 0;
  }
  const Eigen::Vector2d xy = out.telemetry.position_m.head<2>();
  n.path_m += (xy - c.last_xy).norm();
  c.last_xy = xy;
  n.end_ns = t_ns;
}

// The step for the flight log (flight_log.hpp): newest dropped and counted when the ring is full.
void push_flight_sample(DaemonCore& d, const ControlSnapshot& s, const control::StepOutput& out,
                        const ControlLocal& c, bool new_pose, bool new_vision) {
  FlightSample& f = d.flight_sample;
  f.snapshot = s;
  copy2(out.telemetry.feature_action, f.feature_action);
  f.feature_present = out.telemetry.feature_present;
  f.new_pose = new_pose;
  if (new_pose) {
    f.pose = c.pose_raw;
  }
  f.new_vision = new_vision;
  if (new_vision) {
    const VisionResult& v = d.vision_local;
    f.vision_stamp_ns = v.stamp_ns;
    f.vision_published_ns = v.published_ns;
    f.vision_process_ns = v.process_ns;
    f.vision_frame_index = v.frame_index;
    f.vision_sequence = v.sequence;
    f.inliers = v.inliers;
    f.tracked = v.tracked;
    f.detected = v.detected;
    f.vision_lost = v.lost;
  }
  f.event_count = 0;
  f.events_dropped = 0;
  for (const control::Event& e : out.events) {
    if (f.event_count < f.events.size()) {
      f.events[f.event_count++] = e;
    } else {
      ++f.events_dropped;
    }
  }
  if (!d.flight_samples.try_push(f)) {
    d.flight_samples_dropped.add();
  }
}

ControlSnapshot publish_snapshot(DaemonCore& d, const ControlLocal& c,
                                 const control::StepOutput& out, std::int64_t t_ns,
                                 std::int64_t step_ns) {
  ControlSnapshot s;
  s.t_ns = t_ns;
  s.state = out.state;
  s.sub_state = out.sub_state;
  s.failsafes = out.failsafes;
  s.pose_valid = c.pose.valid;
  s.pose_age_ns = c.pose.valid ? t_ns - c.pose.stamp_ns : 0;
  const control::Telemetry& tm = out.telemetry;
  copy3(tm.position_m, s.position_m);
  copy3(tm.velocity_mps, s.velocity_mps);
  s.yaw_rad = tm.yaw_rad;
  copy3(tm.position_sp_m, s.position_sp_m);
  copy3(tm.velocity_sp_mps, s.velocity_sp_mps);
  copy2(tm.goal_velocity_mps, s.goal_velocity_mps);
  copy2(tm.blended, s.blended);
  s.lambda = tm.lambda;
  s.goal_distance_m = tm.goal_distance_m;
  s.vision_valid = c.vision_valid;
  s.vision_age_ns = c.vision_valid ? t_ns - d.vision_local.stamp_ns : 0;
  s.inliers = c.vision_valid ? d.vision_local.inliers : 0;
  const control::Setpoint& sp = out.setpoint;
  s.setpoint_kind = sp.kind;
  s.roll_rad = sp.attitude.roll_rad;
  s.pitch_rad = sp.attitude.pitch_rad;
  s.yaw_rate_rad_s = sp.attitude.yaw_rate_rad_s;
  s.thrust = sp.thrust;
  s.velocity_cmd_mps[0] = sp.velocity.vx_mps;
  s.velocity_cmd_mps[1] = sp.velocity.vy_mps;
  s.velocity_cmd_mps[2] = sp.velocity.vz_mps;
  s.navigation = c.navigation;
  if (s.navigation.min_inliers == std::numeric_limits<std::int32_t>::max()) {
    s.navigation.min_inliers = 0;
  }
  s.radio_connected = d.radio_ptr.load(std::memory_order_acquire) != nullptr;
  s.commands = c.commands;
  s.events_dropped = d.events_dropped.load();
  s.step_events_dropped = c.step_events_dropped;
  s.step_ns = step_ns;
  const VehicleTelemetry& v = c.vehicle;
  s.battery_valid = c.vehicle_input.has_battery;
  s.battery_v = v.vbat_v;
  s.pm_state = v.pm_state;
  s.battery_age_ns = v.t_ns != 0 ? t_ns - v.t_ns : 0;
  s.estimate_valid = v.t_ns != 0 && v.estimate && c.pose.valid;
  if (s.estimate_valid) {
    const Eigen::Vector3d onboard(v.estimate_m[0], v.estimate_m[1], v.estimate_m[2]);
    s.estimate_error_m = (onboard - tm.position_m).norm();
    s.estimate_yaw_error_rad = wrap_pi(v.estimate_yaw_rad - tm.yaw_rad);
    s.estimate_age_ns = t_ns - v.t_ns;
  }
  s.link_silent_ns = c.vehicle_input.link_alive_ns != 0 ? t_ns - c.vehicle_input.link_alive_ns : -1;
  d.snapshot.publish(s);
  return s;
}

// The mocap stages of a pose the control tick takes (Motive's own latencies are reported in
// the frame, NatNet SDK's sFrameOfMocapData timestamps; docs/natnet.md).
void note_pose(Profiler& p, const core::MocapPose& pose, std::int64_t t_ns) {
  if (pose.has_system_latency) {
    p.at(Stage::kMocapSystem).record(static_cast<std::int64_t>(pose.system_latency_s * 1e9F));
  }
  if (pose.has_software_latency) {
    p.at(Stage::kMocapSoftware).record(static_cast<std::int64_t>(pose.software_latency_s * 1e9F));
  }
  p.at(Stage::kMocapArrival).record(t_ns - pose.t_receive_ns);
  if (p.tracing()) {
    // Arrival → taken: mocap frames come faster than their latency, so a slice from the
    // mid-exposure would overlap the next frame's; the mid-exposure is an instant instead.
    p.mocap_trace.slice("mocap frame", pose.t_receive_ns, t_ns, pose.frame_number);
    if (pose.has_mid_exposure) {
      p.mocap_trace.instant("mid-exposure", pose.t_mid_exposure_ns, pose.frame_number);
    }
  }
}

// The command this tick: motors off and the shutdown's landing win over the operator's.
control::Command next_command(DaemonCore& d, ControlLocal& c, control::FlightState state) {
  control::Command command;
  if (d.motors_off_requested.load(std::memory_order_acquire)) {
    if (state != control::FlightState::kEmergency) {
      command.kind = control::CommandKind::kStop;
    }
    return command;
  }
  if (d.land_requested.load(std::memory_order_acquire)) {
    if (!c.land_sent && control::airborne(state) && state != control::FlightState::kLanding) {
      command.kind = control::CommandKind::kLand;
      c.land_sent = true;
    }
    return command;  // operator commands are no longer taken
  }
  d.commands.try_pop(command);
  return command;
}

// The capture stages of a frame the vision thread took at taken_ns.
void note_capture(Profiler& p, const drivers::camera::FrameView& view, std::int64_t taken_ns) {
  const std::int64_t received_ns = view.received_t_ns != 0 ? view.received_t_ns : view.t_ns;
  p.at(Stage::kCaptureKernel).record(received_ns - view.t_ns);
  p.at(Stage::kCaptureQueue).record(taken_ns - received_ns);
  if (p.tracing()) {
    p.capture_trace.slice("frame", view.t_ns, received_ns,
                          static_cast<std::int64_t>(view.sequence));
    p.capture_trace.flow_begin("frame", view.sequence + 1, view.t_ns);
  }
}

// The vision stages of a result published at published_ns (the tracker's stages back to back
// from taken_ns, in the order process() runs them: track, model, detect).
void note_vision(Profiler& p, const core::vision::TrackResult& r, std::uint64_t sequence,
                 std::int64_t taken_ns, std::int64_t published_ns) {
  p.at(Stage::kVision).record(published_ns - taken_ns);
  p.at(Stage::kVisionTrack).record(r.times.track_ns);
  p.at(Stage::kVisionModel).record(r.times.model_ns);
  p.at(Stage::kVisionDetect).record(r.times.detect_ns);
  if (p.tracing()) {
    core::rt::TraceBuffer& t = p.vision_trace;
    t.slice("vision", taken_ns, published_ns, r.inlier_count);
    const std::int64_t track_end = taken_ns + r.times.track_ns;
    const std::int64_t model_end = track_end + r.times.model_ns;
    t.slice("track", taken_ns, track_end, r.tracked_count);
    t.slice("model", track_end, model_end, r.inlier_count);
    t.slice("detect", model_end, model_end + r.times.detect_ns, r.detected_count);
    t.flow_step("frame", sequence + 1, taken_ns);
  }
}

}  // namespace

void run_control(DaemonCore& d, const std::stop_token& stop) {
  ControlLocal c;
  c.low_run = core::vision::LowInlierRun(d.config.localization);
  control::FlightController& controller = *d.controller;
  const int protocol = core::proto::crtp::kProtocolSupervisorPort;
  d.control_loop.run(stop, [&](const platform::Tick& tick) {
    if (d.before_control_step) {
      d.before_control_step();
    }
    const std::int64_t t = tick.wake_ns;
    // Inputs: the newest pose and vision result (their stamps decide freshness).
    bool new_pose = false;
    if (const std::uint64_t g = d.pose_cell.read(c.pose_raw); g != 0 && g != c.pose_generation) {
      c.pose_generation = g;
      c.pose = core::adapters::pose_input(c.pose_raw);
      new_pose = true;
      note_pose(d.profiler, c.pose_raw, t);
    }
    bool new_vision = false;
    if (const std::uint64_t g = d.vision_cell.read(d.vision_local);
        g != 0 && g != c.vision_generation) {
      c.vision_generation = g;
      new_vision = true;
      c.vision_valid = true;
      d.features.clear();
      for (std::uint32_t i = 0; i < d.vision_local.count; ++i) {
        const VisionFeature& f = d.vision_local.features[i];
        d.features.push_back({core::pf::Vec2(f.u_px, f.v_px), f.inlier});
      }
      c.vision.valid = true;
      c.vision.stamp_ns = d.vision_local.stamp_ns;
      c.vision.features = d.features;
      c.vision.inlier_count = static_cast<std::size_t>(std::max(0, d.vision_local.inliers));
      if (d.profiler.tracing()) {
        d.profiler.control_trace.flow_step("frame", d.vision_local.sequence + 1, t);
      }
    }
    Tuning tuning;
    while (d.tunings.try_pop(tuning)) {
      // Checked by the command thread with the same rules; a failure here changes nothing.
      (void)controller.retune(tuning.goal, tuning.field);
    }
    const control::Command command = next_command(d, c, controller.state());
    c.commands += command.kind != control::CommandKind::kNone ? 1 : 0;

    const std::int64_t s0 = platform::now_ns();
    vehicle_input(d, c);
    const control::StepOutput out = controller.step(t, c.pose, c.vision, command, c.vehicle_input);
    const std::int64_t step_ns = platform::now_ns() - s0;
    d.step_time.record(step_ns);
    c.step_events_dropped += out.events.dropped();
    note_navigation(c, out, command, t, new_vision, d.vision_local.inliers);
    if (d.motors_off_requested.load(std::memory_order_acquire)) {
      d.motors_off_steps.fetch_add(1, std::memory_order_acq_rel);
    }

    // Output: newest-only cells of the radio thread, so nothing goes stale behind a queue.
    if (drivers::radio::RadioWorker* radio = d.radio_ptr.load(std::memory_order_acquire)) {
      const core::adapters::TickPackets packets =
          core::adapters::setpoint_packets(out.setpoint, protocol);
      // The first setpoint computed from a new frame or pose carries its stamp (the profile's
      // end-to-end stages, docs/profiling.md).
      drivers::radio::SetpointOrigin origin;
      if (new_vision) {
        origin.frame_ns = d.vision_local.stamp_ns;
        origin.frame_flow = d.profiler.tracing() ? d.vision_local.sequence + 1 : 0;
        d.profiler.at(Stage::kFrameToSetpoint).record(platform::now_ns() - origin.frame_ns);
      }
      if (new_pose && c.pose_raw.has_mid_exposure) {
        origin.mocap_ns = c.pose_raw.t_mid_exposure_ns;
      }
      radio->publish_setpoint(packets.packets[0], t, origin);
      // The mocap pose to the onboard estimator, each new one once (newest-only as well).
      if (new_pose && c.pose.valid) {
        radio->publish_pose(
            core::proto::crtp::encode_external_pose(core::adapters::external_pose(c.pose)), t);
      }
    }
    const ControlSnapshot snapshot = publish_snapshot(d, c, out, t, step_ns);
    if (d.flight_log_on) {
      push_flight_sample(d, snapshot, out, c, new_pose, new_vision);
    }
    const std::int64_t done_ns = platform::now_ns();
    d.profiler.at(Stage::kControlWake).record(tick.latency_ns());
    d.profiler.at(Stage::kControlStep).record(done_ns - t);
    d.profiler.control_trace.slice("control step", t, done_ns, new_vision ? 1 : 0);
    // The events after the snapshot: whoever answers a command from them reads a state at least
    // as new as the step that took it.
    for (const control::Event& e : out.events) {
      if (!d.events.try_push(e)) {
        d.events_dropped.add();
      }
    }
    return true;
  });
}

void run_vision(DaemonCore& d, const std::stop_token& stop) {
  core::adapters::VisionFrame frame;
  frame.reserve(kMaxVisionFeatures);
  VisionResult& result = d.vision_out;  // 48 KiB: a member, not on the thread's stack
  while (!stop.stop_requested()) {
    VisionSource* source = d.vision_source.load(std::memory_order_acquire);
    if (source == nullptr) {
      platform::sleep_for_ns(kNoCameraSleepNs);
      continue;
    }
    core::rt::FramePool* pool = source->camera->frames();
    core::rt::FrameHandle handle = pool->take_newest_wait(kFrameWaitNs);
    if (!handle) {
      continue;
    }
    const drivers::camera::FrameView view = drivers::camera::from_meta(
        handle.meta(), reinterpret_cast<const std::uint8_t*>(handle.data().data()), handle.index());
    const cv::Mat luma(view.height_px, view.width_px, CV_8U, const_cast<std::uint8_t*>(view.luma),
                       static_cast<std::size_t>(view.stride_bytes));
    const std::int64_t t0 = platform::now_ns();
    const core::vision::TrackResult& r = source->tracker->process(luma, view.t_ns);
    handle.reset();
    note_capture(d.profiler, view, t0);
    if (r.status != core::vision::FrameStatus::kOk) {
      d.vision_rejected.add();
      continue;
    }
    frame.assign(r);
    result.stamp_ns = view.t_ns;
    result.frame_index = r.frame_index;
    result.sequence = view.sequence;
    result.inliers = r.inlier_count;
    result.tracked = r.tracked_count;
    result.detected = r.detected_count;
    result.lost = r.lost;
    result.count = 0;
    for (const core::pf::Feature& f : frame.features()) {
      if (result.count == result.features.size()) {
        break;
      }
      result.features[result.count++] = {f.p_px.x(), f.p_px.y(), f.inlier};
    }
    const std::int64_t t1 = platform::now_ns();
    result.process_ns = t1 - t0;
    result.published_ns = t1;
    d.vision_process.record(t1 - t0);
    d.vision_frames.add();
    d.vision_cell.publish(result);
    note_vision(d.profiler, r, view.sequence, t0, platform::now_ns());
  }
}

}  // namespace fbpf::daemon
