#include "core/sim/closed_loop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <Eigen/Geometry>

#include "core/adapters/pose_input.hpp"
#include "core/adapters/setpoint_packets.hpp"
#include "core/adapters/vision_input.hpp"
#include "core/common/units.hpp"
#include "core/control/flight_controller.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "core/sim/crazyflie_firmware.hpp"

namespace fbpf::core::sim {

namespace {

constexpr std::int64_t kTickNs = kNsPerMs;  // the loop's resolution; dynamics step inside
constexpr std::int64_t kCommandRetryNs = 200 * kNsPerMs;

// splitmix64: independent sub-seeds from the trial's seed.
std::uint64_t sub_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::int64_t now(const ClockSource& clock) {
  return clock.now();
}

std::int64_t period_ns(double rate_hz) {
  return static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
}

// A tracker result held back until its latency has passed.
struct VisionSlot {
  std::int64_t publish_ns = 0;
  adapters::VisionFrame frame;
};

// The attitude the simulated vehicle's stabilizer runs: the firmware's setpoint (check() keeps
// velocity mode out: no onboard velocity controller is modelled).
AttitudeTarget stabilizer_target(const FirmwareSetpoint& sp) {
  return sp.mode == FirmwareMode::kAttitude ? sp.attitude : AttitudeTarget{};
}

Expected<void> check(const TrialSetup& s) {
  if (s.arena == nullptr || s.floor == nullptr) {
    return make_error("trial setup needs an arena and its floor map");
  }
  if (!(s.camera_rate_hz > 0.0 && s.camera_rate_hz <= 240.0 && s.control_rate_hz >= 50.0 &&
        s.control_rate_hz <= 1000.0)) {
    return make_error("camera rate must be in (0, 240] Hz and control rate in [50, 1000] Hz");
  }
  if (!(s.timeout_s > 0.0 && s.takeoff_timeout_s > 0.0 && s.hover_before_goal_s >= 0.0)) {
    return make_error("timeouts must be > 0");
  }
  if (s.vision_latency_ns < 0 || s.vision_latency_ns >= period_ns(s.camera_rate_hz) * 3) {
    return make_error("vision latency must be in [0, 3 camera periods)");
  }
  if (auto ok = vision::validate(s.localization); !ok) {
    return make_error("localization." + ok.error().message, "localization." + ok.error().field);
  }
  if (s.control.output_mode != control::OutputMode::kRpyt) {
    return make_error(
        "the simulated vehicle flies legacy RPYT setpoints only (no onboard velocity controller "
        "is modelled)",
        "output_mode");
  }
  return validate(s.mocap);
}

}  // namespace

Expected<TrialResult> run_trial(const TrialSetup& setup, const TrialInput& input,
                                const ClockSource& clock) {
  if (auto ok = check(setup); !ok) {
    return Unexpected(ok.error());
  }
  const Arena& arena = *setup.arena;
  const std::int64_t t_start_ns = now(clock);

  // --- the world ---
  auto camera = vision::CameraModel::create(setup.camera);
  if (!camera) {
    return Unexpected(camera.error());
  }
  if (setup.render_geometry && !(setup.render_geometry->camera().params() == setup.camera)) {
    return make_error("the setup's render geometry was built for another camera");
  }
  auto renderer = setup.render_geometry
                      ? CameraRenderer::create(setup.render_geometry, setup.photometric,
                                               sub_seed(input.seed, 1))
                      : CameraRenderer::create(*camera, setup.photometric, sub_seed(input.seed, 1));
  if (!renderer) {
    return Unexpected(renderer.error());
  }
  QuadrotorState initial;
  initial.position_m = {arena.start_m.x() + input.start_offset_m.x(),
                        arena.start_m.y() + input.start_offset_m.y(), 0.0};
  initial.yaw_rad = arena.start_yaw_rad + input.yaw_offset_rad;
  auto vehicle = Quadrotor::create(setup.vehicle, initial);
  if (!vehicle) {
    return Unexpected(vehicle.error());
  }
  MocapModel mocap(setup.mocap, sub_seed(input.seed, 2));
  // Every setpoint goes to the vehicle as CRTP bytes, read the way the firmware reads them.
  CrazyflieFirmware firmware(setup.firmware);

  // --- the real modules ---
  vision::TrackerConfig tracker_config = setup.tracker;
  tracker_config.localization = setup.localization;
  auto tracker = vision::Tracker::create(tracker_config, *camera);
  if (!tracker) {
    return Unexpected(tracker.error());
  }
  Eigen::Matrix3d k_matrix;
  k_matrix << setup.camera.fx_px, 0.0, setup.camera.cx_px, 0.0, setup.camera.fy_px,
      setup.camera.cy_px, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d r_camera_body = pf::downward_camera_rotation();
  auto image_body = pf::ImageBodyMap::create(k_matrix, r_camera_body);
  if (!image_body) {
    return Unexpected(image_body.error());
  }
  control::ControlParams control_params = setup.control;
  control_params.goal.goal_radius_m = arena.goal_radius_m;
  control_params.failsafe.localization = setup.localization;
  auto controller = control::FlightController::create(control_params, setup.field, *image_body);
  if (!controller) {
    return Unexpected(controller.error());
  }

  const std::size_t capacity = static_cast<std::size_t>(setup.tracker.max_features) * 2 + 16;
  std::array<VisionSlot, 4> slots;
  for (auto& slot : slots) {
    slot.frame.reserve(capacity);
  }
  std::size_t slots_written = 0;
  std::optional<std::size_t> published;  // index of the newest result the controller may see

  TrialResult result;
  TrialMetrics& m = result.metrics;
  m.min_inliers = std::numeric_limits<int>::max();
  const std::int64_t camera_period = period_ns(setup.camera_rate_hz);
  const std::int64_t control_period = period_ns(setup.control_rate_hz);
  const std::int64_t mocap_period = mocap.period_ns();
  const std::int64_t takeoff_limit_ns = static_cast<std::int64_t>(setup.takeoff_timeout_s * 1e9);
  const std::int64_t hover_ns = static_cast<std::int64_t>(setup.hover_before_goal_s * 1e9);
  const std::int64_t nav_limit_ns = static_cast<std::int64_t>(setup.timeout_s * 1e9);

  std::int64_t next_camera = 0;
  std::int64_t next_control = 0;
  std::int64_t next_mocap = 0;
  std::int64_t next_command = 0;
  std::int64_t hover_since = -1;
  std::int64_t nav_start = -1;
  std::uint32_t command_id = 0;
  cv::Mat frame;
  vision::LowInlierRun low_run(setup.localization);
  long inlier_sum = 0;
  int nav_frames = 0;
  int reversal_sign = 0;
  double last_vbar = 0.0;
  double last_lambda = 0.0;
  Vec2 last_xy = initial.position_m.head<2>();
  bool done = false;

  for (std::int64_t t = 0; !done; t += kTickNs) {
    if (nav_start < 0 && t > takeoff_limit_ns + hover_ns) {
      m.end = "no take-off";
      break;
    }
    if (nav_start >= 0 && t - nav_start > nav_limit_ns) {
      m.end = "timeout";
      break;
    }
    if (t >= next_mocap) {
      mocap.capture(t, vehicle->state());
      next_mocap += mocap_period;
    }
    const control::FlightState flight_state = controller->state();
    const bool camera_on = flight_state == control::FlightState::kHovering ||
                           flight_state == control::FlightState::kNavigating;
    if (t >= next_camera && !camera_on) {
      next_camera += camera_period;
    } else if (t >= next_camera) {
      // Interlaced: the odd field is exposed half a frame later; with 1 ms ticks the pose
      // half a frame ahead is not known yet, so both fields use the vehicle's motion model
      // over that half frame (constant velocity, the attitude held).
      const QuadrotorState& s = vehicle->state();
      const CameraPose even = camera_pose(s.position_m, vehicle->rotation(), r_camera_body);
      CameraPose odd = even;
      odd.position_m += s.velocity_mps * (0.5 * static_cast<double>(camera_period) / 1e9);
      const std::int64_t t0 = now(clock);
      renderer->render(*setup.floor, even, odd, frame);
      const std::int64_t t1 = now(clock);
      const vision::TrackResult& r = tracker->process(frame, t);
      const std::int64_t t2 = now(clock);
      result.timing.render_ns += t1 - t0;
      result.timing.track_ns += t2 - t1;
      ++result.timing.frames;
      VisionSlot& slot = slots[slots_written % slots.size()];
      slot.publish_ns = t + setup.vision_latency_ns;
      slot.frame.assign(r);
      ++slots_written;
      if (nav_start >= 0 && r.frame_index > 0) {
        const int inliers = r.inlier_count;
        ++nav_frames;
        inlier_sum += inliers;
        m.min_inliers = std::min(m.min_inliers, inliers);
        if (low_run.add(inliers)) {
          m.localized = false;
        }
        m.lost_frames += low_run.frames() > 0 ? 1 : 0;
        if (setup.record_frames) {
          result.samples.push_back({.t_s = static_cast<double>(t - nav_start) / 1e9,
                                    .position_m = s.position_m,
                                    .inliers = inliers,
                                    .vbar = last_vbar,
                                    .lambda = last_lambda});
        }
      }
      next_camera += camera_period;
    }
    // The newest result whose latency has passed.
    for (std::size_t back = 1; back <= std::min(slots_written, slots.size()); ++back) {
      const std::size_t index = (slots_written - back) % slots.size();
      if (slots[index].publish_ns <= t) {
        published = index;
        break;
      }
    }
    if (t >= next_control) {
      next_control += control_period;
      control::PoseInput pose;
      MocapPose sample;
      if (mocap.latest(t, sample)) {
        pose = adapters::pose_input(sample);
      }
      control::VisionInput vision;
      if (published) {
        vision = slots[*published].frame.input();
      }
      control::Command command;
      const control::FlightState state = controller->state();
      if (t >= next_command) {
        if (state == control::FlightState::kIdle && nav_start < 0) {
          command = {.kind = control::CommandKind::kArm, .id = ++command_id};
          next_command = t + kCommandRetryNs;
        } else if (state == control::FlightState::kArmed) {
          command = {.kind = control::CommandKind::kTakeOff,
                     .id = ++command_id,
                     .height_m = arena.flight_height_m};
          next_command = t + kCommandRetryNs;
        } else if (state == control::FlightState::kHovering && nav_start < 0) {
          if (hover_since < 0) {
            hover_since = t;
          }
          if (t - hover_since >= hover_ns) {
            command = {.kind = control::CommandKind::kGoTo,
                       .id = ++command_id,
                       .goal_xy_m = arena.goal_m,
                       .z_m = arena.flight_height_m};
            next_command = t + kCommandRetryNs;
          }
        }
      }
      const std::int64_t c0 = now(clock);
      const control::StepOutput out = controller->step(t, pose, vision, command);
      result.timing.control_ns += now(clock) - c0;
      for (const control::Event& e : out.events) {
        if (e.kind == control::EventKind::kCommandAccepted &&
            e.command == control::CommandKind::kGoTo && nav_start < 0) {
          nav_start = t;
          m.localized = true;
          last_xy = vehicle->state().position_m.head<2>();
        } else if (e.kind == control::EventKind::kGoalReached && nav_start >= 0) {
          m.reached = true;
          m.end = "goal";
          done = true;
        } else if (e.kind == control::EventKind::kStateChanged && nav_start >= 0 &&
                   e.from == control::FlightState::kNavigating && !m.reached) {
          m.end = std::string("left navigation: ") + control::to_string(e.reason);
          done = true;
        }
      }
      adapters::TickPackets packets =
          adapters::setpoint_packets(out.setpoint, setup.firmware.protocol_version);
      for (std::size_t i = 0; i < packets.count; ++i) {
        if (setup.uplink.on_packet != nullptr) {
          setup.uplink.on_packet(setup.uplink.context, packets.packets[i]);
        }
        firmware.receive(packets.packets[i], t);
      }
      if (nav_start >= 0) {
        const control::Telemetry& tel = out.telemetry;
        const double dt = static_cast<double>(control_period) / 1e9;
        last_vbar = tel.blended.norm();
        last_lambda = tel.lambda;
        if (last_vbar < setup.stall_vbar) {
          m.stall_s += dt;
        }
        const double g = tel.goal_velocity_mps.norm();
        if (g > 0.0) {
          const double along = tel.velocity_sp_mps.head<2>().dot(tel.goal_velocity_mps) / g;
          if (along > setup.reversal_speed_mps) {
            m.reversals += reversal_sign < 0 ? 1 : 0;
            reversal_sign = 1;
          } else if (along < -setup.reversal_speed_mps) {
            m.reversals += reversal_sign > 0 ? 1 : 0;
            reversal_sign = -1;
          }
        }
      }
    }
    vehicle->advance(stabilizer_target(firmware.setpoint(t)), static_cast<double>(kTickNs) / 1e9);
    if (nav_start >= 0) {
      const Vec2 xy = vehicle->state().position_m.head<2>();
      m.path_m += (xy - last_xy).norm();
      last_xy = xy;
      m.time_s = static_cast<double>(t + kTickNs - nav_start) / 1e9;
    }
    result.timing.sim_s = static_cast<double>(t + kTickNs) / 1e9;
  }
  if (nav_start < 0) {
    m.localized = false;
  }
  m.min_inliers = nav_frames > 0 ? m.min_inliers : 0;
  m.mean_inliers = nav_frames > 0 ? static_cast<double>(inlier_sum) / nav_frames : 0.0;
  m.final_distance_m = (vehicle->state().position_m.head<2>() - arena.goal_m).norm();
  result.link = firmware.counts();
  result.timing.total_ns = now(clock) - t_start_ns;
  return result;
}

}  // namespace fbpf::core::sim
