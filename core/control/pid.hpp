// One PID loop with anti-windup, derivative on measurement and output limits (PidParams in
// core/control/params.hpp says the law). Derivative on measurement: a setpoint step does not
// kick the output. Anti-windup: the integral is clamped to ±integral_limit (in output units)
// and does not grow while the output saturates in the error's direction.
// Thread context: thread-bound (owned by one controller).
#pragma once

#include "core/control/low_pass.hpp"
#include "core/control/params.hpp"

namespace fbpf::core::control {

class Pid {
 public:
  explicit Pid(const PidParams& params);

  // One update over dt_s (> 0; 0 holds the integral and the derivative state). The derivative
  // is the low-passed finite difference of `measurement` between calls.
  double update(double setpoint, double measurement, double dt_s);

  // One update with the measurement's rate given (e.g. the vertical velocity for altitude):
  // the D term is −kd·measurement_rate, unfiltered.
  double update_with_rate(double setpoint, double measurement, double measurement_rate,
                          double dt_s);

  // Zeroes the integral and forgets the last measurement (no derivative kick on restart).
  void reset();
  // Sets the integral term (output units), clamped to ±integral_limit: bumpless hand-over.
  void set_integral(double value);

  [[nodiscard]] double integral() const { return integral_; }
  [[nodiscard]] bool saturated() const { return saturated_; }
  [[nodiscard]] const PidParams& params() const { return params_; }

 private:
  double finish(double error, double derivative_term, double dt_s);

  PidParams params_;
  double integral_ = 0.0;  // ki·∫e, output units
  double last_measurement_ = 0.0;
  bool has_last_ = false;
  LowPass<double> rate_filter_;
  bool saturated_ = false;
};

}  // namespace fbpf::core::control
