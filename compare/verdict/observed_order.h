#pragma once
// The observed order of convergence, shared by the verdict of step refinement
// (refinement.h) and the sweep's ladders (compare/sweep/orders.h): how fast an error falls
// as the step shrinks,
//   p = log(e_coarse / e_fine) / log(h_coarse / h_fine),
// which is q for an error proportional to h^q. Runs are in the asymptotic range of an
// integrator when p is within kOrderTolerance of its expected order.

namespace clothcmp {

// How far off the expected order an observed order may be for the runs to count as in the
// asymptotic range.
inline constexpr double kOrderTolerance = 0.5;

// p from the two logarithms, both in the caller's base: the drop of log(error) and the drop
// of log(step) from the coarse run to the fine one. Each caller keeps its base (log2 for a
// halved step, ln along a sweep's ladder) so its printed orders stay the same to the bit.
double observed_order(double log_error_drop, double log_step_drop);

// |observed - expected| <= kOrderTolerance; false when `observed` is NaN.
bool at_expected_order(double observed, int expected_order);

}  // namespace clothcmp
