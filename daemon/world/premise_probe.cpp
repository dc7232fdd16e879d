#include "daemon/world/premise_probe.hpp"

#include <cmath>

#include "core/fbpf/image_body_map.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/quadrotor.hpp"

namespace fbpf::world {

namespace vision = core::vision;

Expected<std::vector<ProbeSample>> probe_straight_line(const core::sim::TrialSetup& setup,
                                                       double speed_mps) {
  auto camera = vision::CameraModel::create(setup.camera);
  if (!camera) {
    return Unexpected(camera.error());
  }
  auto renderer =
      setup.render_geometry
          ? core::sim::CameraRenderer::create(setup.render_geometry, setup.photometric, 1)
          : core::sim::CameraRenderer::create(*camera, setup.photometric, 1);
  if (!renderer) {
    return Unexpected(renderer.error());
  }
  auto tracker = vision::Tracker::create(setup.tracker, *camera);
  if (!tracker) {
    return Unexpected(tracker.error());
  }
  const core::sim::Arena& arena = *setup.arena;
  const core::sim::Vec2 line = arena.goal_m - arena.start_m;
  const double length = line.norm();
  const double yaw = std::atan2(line.y(), line.x());
  const Eigen::Matrix3d r_world_body = core::sim::rotation_from_euler(0.0, 0.0, yaw);
  const double step_m = speed_mps / setup.camera_rate_hz;
  std::vector<ProbeSample> out;
  cv::Mat frame;
  std::int64_t t_ns = 0;
  for (double along = 0.0; along <= length; along += step_m) {
    const core::sim::Vec2 xy = arena.start_m + line * (along / length);
    const auto pose = core::sim::camera_pose({xy.x(), xy.y(), arena.flight_height_m}, r_world_body,
                                             core::pf::downward_camera_rotation());
    renderer->render(*setup.floor, pose, pose, frame);
    const vision::TrackResult& r = tracker->process(frame, t_ns);
    t_ns += static_cast<std::int64_t>(1e9 / setup.camera_rate_hz);
    if (r.frame_index > 0) {
      out.push_back({along, r.inlier_count});
    }
  }
  return out;
}

}  // namespace fbpf::world
