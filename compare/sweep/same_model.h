#pragma once
// Pairs of families that follow one discrete motion (docs/sweep.md, "Between families, and
// the same model"): their costs at equal steps compare equal work.
#include <string>
#include <vector>

#include "compare/sweep/errors.h"

namespace clothcmp {

struct SweepResult;

// A mycloth family that follows a Bullet family's discrete motion: their references are
// at most kSameModelFraction (compare/verdict/matched.h) of the smaller ladder error apart
// (time-averaged RMS), so at one step the two have the same error on every measure, and
// their costs at equal steps compare equal work whether or not either converged.
struct SameModel {
  int mycloth = -1, bullet = -1;                // families
  double discrepancy = ErrorFigures::kUnknown;  // m, rms_mean between the references
  double fraction = ErrorFigures::kUnknown;     // of the smaller ladder error
  std::vector<int> steps;                       // rungs both ran
  std::vector<double> ratio;                    // Bullet's cost / mycloth's, per rung
  std::vector<double> error_gap;                // m, |rms_mean difference| per rung
};
std::vector<SameModel> same_models(const SweepResult& result);
std::string same_model_text(const SweepResult& result, const SameModel& same);

}  // namespace clothcmp
