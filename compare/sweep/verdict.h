#pragma once
// The sweep's one-line verdict (docs/sweep.md, "The verdict"): the fastest configuration at
// or under an error threshold, built only on the families whose reference and measure
// converge.
#include <array>
#include <string>
#include <vector>

#include "compare/sweep/measure.h"
#include "compare/sweep/orders.h"

namespace clothcmp {

struct SweepResult;

// The fold-insensitive measures in the order the verdict tries them when the default
// measure does not qualify (sweep_verdict).
inline constexpr std::array<ErrorMeasure, 3> kFallbackMeasures = {
    ErrorMeasure::centre_height, ErrorMeasure::drape_last, ErrorMeasure::chamfer_last};
static_assert(fold_insensitive(kFallbackMeasures[0]) && fold_insensitive(kFallbackMeasures[1]) &&
              fold_insensitive(kFallbackMeasures[2]));

struct SweepVerdict {
  double threshold = 0.0;  // in the measure's stored unit (m, or a fraction)
  bool threshold_given = false;
  ErrorMeasure measure = ErrorMeasure::rms_mean;  // the measure the verdict (and front) use
  bool measure_automatic = false;                 // switched from the default (see text)
  int fastest = -1;                // index into points: the fastest at or under the threshold
  int fastest_other = -1;          // the fastest of the other kind (mycloth / Bullet), -1 if none
  double ratio = 0.0;              // cost of fastest_other / cost of fastest
  std::vector<int> families_used;  // the families that qualify on `measure`
  // One per family left out: "bullet-classic left out: its reference did not converge ..."
  std::vector<std::string> left_out;
  std::string text;                // the printed line
  std::vector<std::string> notes;  // references not converged on the measure, etc.
};

// Why a family is left out of a verdict on `measure` ("" when it qualifies): its reference
// is missing or failed, its reference did not converge on the measure
// (SweepReference::converged), or the measure does not converge along its ladder
// (MeasureOrder::converges). `orders`: family_orders(result).
std::string left_out_reason(const SweepResult& result, const std::vector<FamilyOrders>& orders,
                            int family, ErrorMeasure measure);

// The verdict (pure), built only on the families that qualify on the measure
// (left_out_reason). The measure is settings.measure; when that was not given and it does
// not qualify both a mycloth and a Bullet family, the first of kFallbackMeasures that does
// (else the first that qualifies a mycloth family, when the measure qualifies none), and
// the text says so; with a threshold given, only measures of the threshold's unit. No
// qualifying family: the text says so and names no configuration. The threshold, when not
// given, comes from the qualifying families' points.
SweepVerdict sweep_verdict(const SweepResult& result);

}  // namespace clothcmp
