// The live world's log and param ports (docs/crtp.md §8), answered on the CRTP thread by the
// simulated Crazyflie's services (core/sim/log_param_service.hpp): the firmware's TOCs, log
// blocks sent at their periods to the last peer that spoke to them, parameters read and
// written. The values come from the physics thread's latest truth: the onboard estimate is the
// true pose (an ideal estimator), the battery drains with the motors' thrust
// (core/sim/battery.hpp) when it has a capacity, and pm.state follows pm.lowVoltage /
// pm.criticalLowVoltage with the firmware's 5 s debounce. Nothing here allocates (the CRTP
// thread is an RT thread).
#include <cmath>

#include "daemon/world/live_world_impl.hpp"

namespace fbpf::world {

using namespace live;  // NOLINT(google-build-using-namespace): the world's own internals

namespace {

// While a log block runs, the CRTP thread wakes this often to send what is due (the firmware's
// timers run at 1 ms; 5 ms keeps a 10 ms block within half a period).
constexpr int kLogWakeMs = 5;
constexpr double kMaxThrust = 65535.0;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
// supervisor.info bits (supervisor.c): can fly, is flying, is locked.
constexpr unsigned kInfoCanFly = 1u << 3;
constexpr unsigned kInfoIsFlying = 1u << 4;
constexpr unsigned kInfoIsLocked = 1u << 6;

}  // namespace

int LiveWorld::Impl::crtp_wait_ms() const {
  for (const auto& v : vehicles) {
    if (v->log_param.active_blocks() > 0) {
      return kLogWakeMs;
    }
  }
  return kCrtpPollMs;
}

void LiveWorld::Impl::refresh_log_values(Vehicle& v, std::int64_t t_ns) {
  TruthWords w;
  if (v.truth.read(w) == 0) {
    return;  // no physics step yet
  }
  double dt_s = 0.0;
  if (v.battery_t_ns != 0 && t_ns > v.battery_t_ns) {
    dt_s = static_cast<double>(t_ns - v.battery_t_ns) * 1e-9;
    v.battery.drain(static_cast<double>(w.scalars.thrust) / kMaxThrust, dt_s);
  }
  v.battery_t_ns = t_ns;
  const double vbat = v.battery.voltage();
  v.log_param.set_log("pm.vbat", vbat);
  v.log_param.set_log("pm.vbatMV", std::round(vbat * 1000.0));
  v.log_param.set_log("pm.batteryLevel", v.battery.level_pct());
  v.log_param.set_log(
      "pm.state",
      v.battery.judge_state(v.log_param.param("pm.lowVoltage").value_or(0.0),
                            v.log_param.param("pm.criticalLowVoltage").value_or(0.0), dt_s));
  // Full names spelled out: set_log() compares views, so nothing here allocates.
  constexpr const char* kPosition[] = {"stateEstimate.x", "stateEstimate.y", "stateEstimate.z"};
  constexpr const char* kVelocity[] = {"stateEstimate.vx", "stateEstimate.vy", "stateEstimate.vz"};
  for (int i = 0; i < 3; ++i) {
    v.log_param.set_log(kPosition[i], w.position_m[i]);
    v.log_param.set_log(kVelocity[i], w.velocity_mps[i]);
  }
  const double roll_deg = w.scalars.roll_rad * kRadToDeg;
  const double pitch_deg = w.scalars.pitch_rad * kRadToDeg;
  const double yaw_deg = w.scalars.yaw_rad * kRadToDeg;
  v.log_param.set_log("stateEstimate.roll", roll_deg);
  v.log_param.set_log("stateEstimate.pitch", pitch_deg);
  v.log_param.set_log("stateEstimate.yaw", yaw_deg);
  v.log_param.set_log("stabilizer.roll", roll_deg);
  v.log_param.set_log("stabilizer.pitch", pitch_deg);
  v.log_param.set_log("stabilizer.yaw", yaw_deg);
  v.log_param.set_log("stabilizer.thrust", w.scalars.thrust);
  unsigned info = 0;
  if (w.scalars.supervisor == sim::SupervisorState::kLocked) {
    info |= kInfoIsLocked;
  } else {
    info |= kInfoCanFly;
  }
  if (w.scalars.motors_on) {
    info |= kInfoIsFlying;
  }
  v.log_param.set_log("supervisor.info", info);
}

bool LiveWorld::Impl::answer_log_param(Vehicle& v, const crtp::Packet& p, const sockaddr_in& from,
                                       std::int64_t t_ns) const {
  if (p.port() != crtp::Port::kLog && p.port() != crtp::Port::kParam) {
    return false;
  }
  if (v.boot_ns == 0) {
    v.boot_ns = t_ns;
  }
  v.log_peer = from;
  refresh_log_values(v, t_ns);
  if (const auto reply = v.log_param.handle(p, t_ns - v.boot_ns)) {
    std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
    v.send_to(from, frame.data(), reply->write_frame(frame));
  }
  return true;
}

void LiveWorld::Impl::send_due_log(Vehicle& v, std::int64_t t_ns) const {
  if (!v.log_peer || v.log_param.active_blocks() == 0) {
    return;
  }
  refresh_log_values(v, t_ns);
  std::array<crtp::Packet, sim::LogParamService::kMaxBlocks> due;
  const std::size_t n = v.log_param.due(t_ns - v.boot_ns, due);
  for (std::size_t i = 0; i < n; ++i) {
    std::array<std::uint8_t, crtp::kMaxFrameBytes> frame{};
    v.send_to(*v.log_peer, frame.data(), due[i].write_frame(frame));
  }
}

}  // namespace fbpf::world
