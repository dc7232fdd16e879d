// Two fbpfd, one per vehicle, in one live world (issue #16 point 5, fbpfd@.service): each daemon
// has its own CRTP link, camera and command socket, and both follow their own rigid body in the
// one NatNet multicast stream (two receivers of the group on lo). The world's truth shows each
// vehicle flown by its own daemon only. Bounds on time are generous: the machine is shared.
#include <iostream>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "daemon/world/live_world.hpp"
#include "tests/integration/daemon/daemon_support.hpp"
#include "tests/integration/daemon/flight_support.hpp"
#include "tests/support/sanitizers.hpp"

namespace fbpf::test {
namespace {

using nlohmann::json;

Eigen::Vector2d xy(const world::LiveWorld& w, int k) {
  return w.truth(k).position_m.head<2>();
}

// goto (x, y) at the flight height.
void fly_to(Client& c, const world::LiveWorld& w, const Eigen::Vector2d& to) {
  const json reply = command(
      c, {{"cmd", "goto"}, {"x", to.x()}, {"y", to.y()}, {"z", w.layout().flight_height_m}});
  EXPECT_TRUE(reply.value("ok", false)) << reply.dump();
}

// The navigation once it ended (or as it was when `timeout_s` passed).
json navigation_when_done(Client& c, double timeout_s) {
  json navigation;
  wait_until(
      [&] {
        navigation = status(c)["navigation"];
        return navigation.is_object() && !navigation.value("active", true);
      },
      timeout_s);
  return navigation;
}

TEST(TwoVehicles, EachDaemonFliesItsOwnVehicleInOneWorld) {
  SocketDir dir;
  world::LiveWorldOptions o = world_options(dir);
  o.vehicles = 2;
  auto started = world::LiveWorld::start(o);
  ASSERT_TRUE(started) << started.error().message;
  const world::LiveWorld& w = **started;
  ASSERT_EQ(w.body_name(1), "cf2");
  ASSERT_NE(w.radio_uri(0), w.radio_uri(1));
  ASSERT_NE(w.camera_uri(0), w.camera_uri(1));
  // cf2 stands the spacing to the left of cf1 (seen towards the goal: +y in the paper arena).
  EXPECT_NEAR((xy(w, 1) - xy(w, 0)).y(), o.vehicle_spacing_m, 0.15);

  InProcessDaemon cf1(
      flight_config(w.radio_uri(0), w.mocap_uri(0), w.camera_uri(0), dir, "cf1.sock"));
  InProcessDaemon cf2(
      flight_config(w.radio_uri(1), w.mocap_uri(1), w.camera_uri(1), dir, "cf2.sock"));
  ASSERT_TRUE(cf1.daemon && cf2.daemon);
  Client c1(cf1.socket());
  Client c2(cf2.socket());
  ASSERT_TRUE(c1.connected() && c2.connected());
  // Both follow their own body in the one stream, each with its own link and camera.
  for (Client* c : {&c1, &c2}) {
    ASSERT_TRUE(wait_until(
        [&] {
          const json s = status(*c);
          return s["flight"].value("pose_valid", false) &&
                 device(s, "camera").value("state", "") == "streaming";
        },
        20.0))
        << status(*c).dump(2);
  }
  const Eigen::Vector2d start1 = xy(w, 0);
  const Eigen::Vector2d start2 = xy(w, 1);
  // Each daemon's pose is its own vehicle's.
  const auto pose_xy = [](Client& c) {
    const json p = status(c)["flight"]["position"];
    return p.is_array() ? Eigen::Vector2d(p[0].get<double>(), p[1].get<double>())
                        : Eigen::Vector2d(-1.0, -1.0);
  };
  EXPECT_LT((pose_xy(c1) - start1).norm(), 0.02);
  EXPECT_LT((pose_xy(c2) - start2).norm(), 0.02);
  if (FBPF_THREAD_SANITIZER) {
    // Two daemons' vision and the world's two renders run several times slower than real time
    // under TSan on a shared machine, and the poses go stale in the take-off: TSan has seen every
    // thread of both daemons and the world stream, which is what it checks here.
    GTEST_SKIP() << "two vehicles in flight: not under TSan (the streams were checked)";
  }

  // cf1 takes off: cf2 stays on the floor, motors off.
  ASSERT_NO_FATAL_FAILURE(take_off(c1, w));
  EXPECT_GT(w.truth(0).position_m.z(), 0.3);
  EXPECT_LT(w.truth(1).position_m.z(), 0.01);
  EXPECT_FALSE(w.truth(1).motors_on);
  ASSERT_NO_FATAL_FAILURE(take_off(c2, w));

  // Each flies its own goto at once, in opposite directions over the textured floor: cf1 to the
  // right (−y, on the start carpet), cf2 to the left (+y, onto the rug).
  const Eigen::Vector2d goal1 = start1 + Eigen::Vector2d(0.0, -0.25);
  const Eigen::Vector2d goal2 = start2 + Eigen::Vector2d(0.0, 0.4);
  fly_to(c1, w, goal1);
  fly_to(c2, w, goal2);
  constexpr double kTimeoutS = 30.0;
  const json n1 = navigation_when_done(c1, kTimeoutS);
  const json n2 = navigation_when_done(c2, kTimeoutS);
  ASSERT_TRUE(n1.is_object() && n2.is_object()) << n1.dump() << n2.dump();
  EXPECT_TRUE(n1.value("reached", false)) << n1.dump(2);
  EXPECT_TRUE(n2.value("reached", false)) << n2.dump(2);
  std::cout << "cf1 at " << xy(w, 0).transpose() << " (goal " << goal1.transpose() << "), cf2 at "
            << xy(w, 1).transpose() << " (goal " << goal2.transpose() << ")\n";
  EXPECT_LT((xy(w, 0) - goal1).norm(), 0.2);
  EXPECT_LT((xy(w, 1) - goal2).norm(), 0.2);
  // Each moved its own way only.
  EXPECT_LT(xy(w, 0).y(), start1.y() - 0.15);
  EXPECT_GT(xy(w, 1).y(), start2.y() + 0.25);
  EXPECT_NEAR(xy(w, 0).x(), start1.x(), 0.15);
  EXPECT_NEAR(xy(w, 1).x(), start2.x(), 0.15);

  // cf1 lands: cf2 keeps hovering where its daemon left it.
  land(c1, w, 0);
  EXPECT_GT(w.truth(1).position_m.z(), 0.3);
  EXPECT_TRUE(w.truth(1).motors_on);
  EXPECT_LT((xy(w, 1) - goal2).norm(), 0.2);
  land(c2, w, 1);
}

}  // namespace
}  // namespace fbpf::test
