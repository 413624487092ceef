#include "core/timing.h"

#include <climits>
#include <cmath>

namespace clothcmp {

int steps_in_interval(double interval, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt) || !(interval > 0.0) || !std::isfinite(interval)) {
    return 0;
  }
  const double ratio = interval / dt;
  if (!(ratio >= 0.5 && ratio <= static_cast<double>(INT_MAX))) return 0;
  const long long steps = std::llround(ratio);
  const bool divides =
      std::abs(static_cast<double>(steps) * dt - interval) <= kStepDivideTolerance * interval;
  return divides ? static_cast<int>(steps) : 0;
}

}  // namespace clothcmp
