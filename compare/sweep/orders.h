#pragma once
// The observed order of convergence of each measure along a family's ladder, and whether
// the measure converges along it (docs/sweep.md, "Observed order and convergence along the
// ladder").
#include <array>
#include <span>
#include <string>
#include <vector>

#include "compare/sweep/errors.h"
#include "compare/sweep/measure.h"

namespace clothcmp {

struct SweepResult;

// The observed order of convergence of one measure along a family's ladder.
// Method: the least-squares slope of ln(error) against ln(dt) (dt = 1 / (fps x steps))
// over the rungs with a finite positive error; also the range of the rung-to-rung orders
// ln(e_i / e_(i+1)) / ln(n_(i+1) / n_i). With errors halving per halved step it is 1.
// The rule (the measure converges along the ladder), with p the slope, q the expected
// order of the family's integrator:
//   (a) at least 2 such rungs and |p - q| <= kOrderTolerance (0.5,
//       compare/verdict/observed_order.h), or
//   (b) at least kConsistentRungs (3) such rungs, p >= kPositiveOrder (0.5) and every
//       rung-to-rung order > 0 (the error falls at every refinement): positive and
//       consistent, though not at the expected order (contact, the cap, friction).
inline constexpr double kPositiveOrder = 0.5;
inline constexpr int kConsistentRungs = 3;
struct MeasureOrder {
  double order = ErrorFigures::kUnknown;    // p, the least-squares slope
  double lowest = ErrorFigures::kUnknown;   // the smallest rung-to-rung order
  double highest = ErrorFigures::kUnknown;  // the largest
  int rungs = 0;                            // rungs with a finite positive error
  bool converges = false;                   // by the rule above
  std::string why;                          // which part of the rule holds, or fails
};
MeasureOrder observed_order(std::span<const int> steps, std::span<const double> errors,
                            int expected_order);

struct FamilyOrders {
  int family = 0;
  int expected_order = 1;
  std::array<MeasureOrder, kMeasureCount> measures;  // in kAllMeasures order
  const MeasureOrder& of(ErrorMeasure measure) const {
    return measures[static_cast<std::size_t>(measure)];
  }
};
// The observed order of every family and measure, from the points (pure).
std::vector<FamilyOrders> family_orders(const SweepResult& result);

}  // namespace clothcmp
