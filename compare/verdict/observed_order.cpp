#include "compare/verdict/observed_order.h"

#include <cmath>

namespace clothcmp {

double observed_order(double log_error_drop, double log_step_drop) {
  return log_error_drop / log_step_drop;
}

bool at_expected_order(double observed, int expected_order) {
  return std::abs(observed - expected_order) <= kOrderTolerance;
}

}  // namespace clothcmp
