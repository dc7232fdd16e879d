#include "core/control/pid.hpp"

#include <algorithm>
#include <cmath>

namespace fbpf::core::control {

Pid::Pid(const PidParams& params)
    : params_(params), rate_filter_(params.derivative_cutoff_hz, 0.0) {}

double Pid::update(double setpoint, double measurement, double dt_s) {
  double rate = rate_filter_.value();
  if (has_last_ && dt_s > 0.0) {
    rate = rate_filter_.update((measurement - last_measurement_) / dt_s, dt_s);
  }
  if (dt_s > 0.0 || !has_last_) {
    last_measurement_ = measurement;
    has_last_ = true;
  }
  return finish(setpoint - measurement, -params_.kd * rate, dt_s);
}

double Pid::update_with_rate(double setpoint, double measurement, double measurement_rate,
                             double dt_s) {
  last_measurement_ = measurement;
  has_last_ = true;
  return finish(setpoint - measurement, -params_.kd * measurement_rate, dt_s);
}

double Pid::finish(double error, double derivative_term, double dt_s) {
  const double limit = params_.output_limit;
  const double proportional = params_.kp * error;
  // Integral separation: the integrator sees the error clamped to the band, so a large step
  // charges it slowly while a steady offset beyond the band still integrates away.
  const double band = params_.integral_band;
  const double integrated_error = band > 0.0 ? std::clamp(error, -band, band) : error;
  if (dt_s > 0.0 && params_.ki != 0.0) {
    const double candidate = std::clamp(integral_ + params_.ki * integrated_error * dt_s,
                                        -params_.integral_limit, params_.integral_limit);
    const double unsaturated = proportional + candidate + derivative_term;
    // Conditional integration: while the output is saturated, the integral may only move in
    // the direction that brings the output back inside.
    const bool winding_up = (unsaturated > limit && candidate > integral_) ||
                            (unsaturated < -limit && candidate < integral_);
    if (!winding_up) {
      integral_ = candidate;
    }
  }
  const double output = proportional + integral_ + derivative_term;
  saturated_ = output > limit || output < -limit;
  return std::clamp(output, -limit, limit);
}

void Pid::reset() {
  integral_ = 0.0;
  has_last_ = false;
  rate_filter_.reset(0.0);
  saturated_ = false;
}

void Pid::set_integral(double value) {
  integral_ = std::clamp(value, -params_.integral_limit, params_.integral_limit);
}

}  // namespace fbpf::core::control
