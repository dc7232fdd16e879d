#include "core/control/flight_controller.hpp"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "tests/unit/control/rig.hpp"

namespace fbpf::core::control {
namespace {

using testing::Rig;

TEST(FlightScenario, TakeOffGoToLand) {
  Rig rig;
  ASSERT_TRUE(rig.take_off());
  std::printf("hover at t=%.2f z=%.3f thrust=%u\n", rig.now_s(), rig.plant.position_m.z(),
              rig.last.setpoint.rpyt.thrust);
  rig.run_for(2.0);
  std::printf("z=%.3f x=%.3f y=%.3f\n", rig.plant.position_m.z(), rig.plant.position_m.x(),
              rig.plant.position_m.y());
  rig.go_to(3.5, 1.5);
  EXPECT_EQ(rig.last.state, FlightState::kNavigating);
  ASSERT_TRUE(rig.run_until_state(FlightState::kHovering, 30.0));
  std::printf("goal at t=%.2f pos=%.3f %.3f %.3f\n", rig.now_s(), rig.plant.position_m.x(),
              rig.plant.position_m.y(), rig.plant.position_m.z());
  rig.command(CommandKind::kLand);
  for (int i = 0; i < 300 && rig.last.state != FlightState::kIdle; ++i) {
    rig.tick();
    if (i % 10 == 0 || rig.last.state == FlightState::kIdle)
      std::printf("t=%.2f z=%.3f vz=%.3f thr=%u zsp=%.3f\n", rig.now_s(), rig.plant.position_m.z(),
                  rig.plant.velocity_mps.z(), rig.last.setpoint.rpyt.thrust,
                  rig.last.telemetry.position_sp_m.z());
  }
  for (int i = 0; i < 20; ++i) {
    rig.tick();
    std::printf("t=%.2f z=%.3f vz=%.3f thr=%u\n", rig.now_s(), rig.plant.position_m.z(),
                rig.plant.velocity_mps.z(), rig.last.setpoint.rpyt.thrust);
  }
  std::printf("landed at t=%.2f touchdown %.3f\n", rig.now_s(), rig.plant.touchdown_speed_mps);
  for (const auto& e : rig.events) {
    std::printf("%.2f %s %s %s->%s\n", Rig::seconds_at(e.t_ns), to_string(e.kind),
                to_string(e.reason), to_string(e.from), to_string(e.to));
  }
}

}  // namespace
}  // namespace fbpf::core::control
