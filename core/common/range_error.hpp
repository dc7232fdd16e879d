// fbpf's one shape for a value outside its range, used by every validate() and by the
// configuration reader:
//
//   "<field>: <value> is out of range: must be <rule>"     Error::field = <field>
//
// <rule> reads as config/fbpf.toml writes ranges: "in [0, 1]", "in (0, inf]", "> 0 and finite".
// The configuration reader strips "<field>: " and prefixes the file, line and table instead.
// Thread context: pure functions, reentrant; they allocate (start-up and tools only).
#pragma once

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>

#include "core/common/expected.hpp"

namespace fbpf {

// A closed or open interval; the default holds every finite number.
struct Interval {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  // Finite and inside.
  [[nodiscard]] bool contains(double value) const {
    if (!std::isfinite(value)) {
      return false;
    }
    const bool above = min_open ? value > min : value >= min;
    const bool below = max_open ? value < max : value <= max;
    return above && below;
  }
};

// A number as errors print it: up to 15 significant digits, no trailing zeros ("0.01", "120").
[[nodiscard]] inline std::string number_text(double value) {
  std::ostringstream text;
  text << std::setprecision(15) << value;
  return text.str();
}

// "in [0, 1]", "in (0, inf]".
[[nodiscard]] inline std::string to_string(const Interval& interval) {
  return "in " + std::string(interval.min_open ? "(" : "[") + number_text(interval.min) + ", " +
         number_text(interval.max) + (interval.max_open ? ")" : "]");
}

[[nodiscard]] inline Unexpected<Error> range_error(std::string_view field, double value,
                                                   std::string_view rule) {
  return make_error(std::string(field) + ": " + number_text(value) + " is out of range: must be " +
                        std::string(rule),
                    std::string(field));
}

[[nodiscard]] inline Unexpected<Error> range_error(std::string_view field, double value,
                                                   const Interval& interval) {
  return range_error(field, value, to_string(interval));
}

// Success when `value` lies in `interval`, else its range_error.
[[nodiscard]] inline Expected<void> check_range(std::string_view field, double value,
                                                const Interval& interval) {
  if (interval.contains(value)) {
    return {};
  }
  return range_error(field, value, interval);
}

}  // namespace fbpf
