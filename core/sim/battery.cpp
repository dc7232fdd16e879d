#include "core/sim/battery.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace fbpf::core::sim {

namespace {

// Open-circuit voltage of a LiPo cell by state of charge (a typical discharge curve).
struct CurvePoint {
  double charge;
  double volts;
};
constexpr std::array<CurvePoint, 7> kOpenCircuit = {
    {{0.0, 3.0}, {0.05, 3.45}, {0.1, 3.6}, {0.3, 3.75}, {0.6, 3.85}, {0.9, 4.1}, {1.0, 4.2}}};
constexpr double kSecondsPerHour = 3600.0;
constexpr double kMaPerA = 1000.0;

double open_circuit_volts(double charge) {
  for (std::size_t i = 1; i < kOpenCircuit.size(); ++i) {
    if (charge <= kOpenCircuit[i].charge) {
      const CurvePoint& a = kOpenCircuit[i - 1];
      const CurvePoint& b = kOpenCircuit[i];
      return a.volts + (b.volts - a.volts) * (charge - a.charge) / (b.charge - a.charge);
    }
  }
  return kOpenCircuit.back().volts;
}

}  // namespace

Battery::Battery(const BatteryOptions& options)
    : options_(options),
      charge_(std::clamp(options.initial_charge, 0.0, 1.0)),
      current_a_(options.idle_current_a) {}

void Battery::drain(double thrust, double dt_s) {
  const double t = std::isfinite(thrust) ? std::clamp(thrust, 0.0, 1.0) : 0.0;
  current_a_ = options_.idle_current_a + options_.full_thrust_current_a * std::pow(t, 1.5);
  if (dt_s > 0.0 && options_.capacity_mah > 0.0) {
    const double used_mah = current_a_ * kMaPerA * dt_s / kSecondsPerHour;
    charge_ = std::max(0.0, charge_ - used_mah / options_.capacity_mah);
  }
}

double Battery::voltage() const {
  return std::max(0.0, open_circuit_volts(charge_) - current_a_ * options_.internal_resistance_ohm);
}

int Battery::level_pct() const {
  return static_cast<int>(std::lround(charge_ * 100.0));
}

std::int8_t Battery::state(double low_voltage, double critical_voltage) const {
  const double v = voltage();
  if (v < critical_voltage) {
    return kPmShutDown;
  }
  return v < low_voltage ? kPmLowPower : kPmBattery;
}

std::int8_t Battery::judge_state(double low_voltage, double critical_voltage, double dt_s) {
  const double v = voltage();
  const double dt = std::max(0.0, dt_s);
  below_low_s_ = v < low_voltage ? below_low_s_ + dt : 0.0;
  below_critical_s_ = v < critical_voltage ? below_critical_s_ + dt : 0.0;
  if (below_critical_s_ > kLowTimeoutS) {
    return kPmShutDown;
  }
  return below_low_s_ > kLowTimeoutS ? kPmLowPower : kPmBattery;
}

}  // namespace fbpf::core::sim
