#include "compare/sweep/result.h"

#include <cmath>

namespace clothcmp {

bool SweepReference::converged(ErrorMeasure measure) const {
  const double c = change.value(measure), s = smallest.value(measure);
  return !failed && std::isfinite(c) && (!std::isfinite(s) || c <= kConvergedFraction * s);
}

const SweepReference* reference_of(const SweepResult& result, int family) {
  for (const SweepReference& r : result.references) {
    if (r.family == family) return &r;
  }
  return nullptr;
}

const SweepTwin* twin_of(const SweepResult& result, int family) {
  for (const SweepTwin& t : result.twins) {
    if (t.bullet == family) return &t;
  }
  return nullptr;
}

}  // namespace clothcmp
