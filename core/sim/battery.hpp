// The Crazyflie's 1S LiPo as the log variables show it (pm.vbat, pm.vbatMV, pm.state,
// pm.batteryLevel): charge drawn by the motors in proportion to thrust^1.5 (propeller power),
// the open-circuit voltage from the state of charge, minus the sag of the internal resistance
// under load. The firmware's pm.state (pm_stm32f4.c): 0 on battery, 3 low power below
// pm.lowVoltage; the figures here (250 mAh, ~2.5 A at hover, ~6 minutes of hover from full)
// are a Crazyflie 2.1's order of magnitude, not a measured cell.
// Thread context: thread-bound; no allocation.
#pragma once

#include <cstdint>

namespace fbpf::core::sim {

struct BatteryOptions {
  double capacity_mah = 250.0;
  double idle_current_a = 0.1;         // electronics, radio
  double full_thrust_current_a = 8.0;  // four motors at full thrust
  double internal_resistance_ohm = 0.15;
  double initial_charge = 1.0;  // state of charge, 0..1
};

inline constexpr std::int8_t kPmBattery = 0;  // the firmware's PMStates
inline constexpr std::int8_t kPmLowPower = 3;
inline constexpr std::int8_t kPmShutDown = 4;

class Battery {
 public:
  explicit Battery(const BatteryOptions& options = {});

  // `thrust` is the motors' share of full thrust, 0..1 (clamped); `dt_s` the time step.
  void drain(double thrust, double dt_s);

  [[nodiscard]] double charge() const { return charge_; }  // 0..1
  // The terminal voltage under the last step's load.
  [[nodiscard]] double voltage() const;
  [[nodiscard]] int level_pct() const;  // pm.batteryLevel
  // pm.state for the firmware's thresholds (pm.lowVoltage, pm.criticalLowVoltage), judged on
  // this instant's voltage alone.
  [[nodiscard]] std::int8_t state(double low_voltage, double critical_voltage) const;
  // pm.state as pm_stm32f4.c reports it: low power (shutdown) once the voltage has stayed below
  // low_voltage (critical_voltage) for kLowTimeoutS, so a take-off's sag does not count; back to
  // battery as soon as it is above. `dt_s`: the time since the last call.
  static constexpr double kLowTimeoutS = 5.0;  // PM_BAT_LOW_TIMEOUT
  std::int8_t judge_state(double low_voltage, double critical_voltage, double dt_s);

 private:
  BatteryOptions options_;
  double charge_;
  double current_a_;
  double below_low_s_ = 0.0;
  double below_critical_s_ = 0.0;
};

}  // namespace fbpf::core::sim
