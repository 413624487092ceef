#include "compare/sweep/same_model.h"

#include <algorithm>
#include <cmath>

#include "compare/sweep/result.h"
#include "compare/verdict/matched.h"
#include "core/text.h"

namespace clothcmp {

std::vector<SameModel> same_models(const SweepResult& result) {
  std::vector<SameModel> out;
  for (const SweepDiscrepancy& d : result.discrepancies) {
    const bool a_bullet = result.families[d.a].bullet, b_bullet = result.families[d.b].bullet;
    if (a_bullet == b_bullet) continue;
    SameModel same;
    same.mycloth = a_bullet ? d.b : d.a;
    same.bullet = a_bullet ? d.a : d.b;
    same.discrepancy = d.figures.rms_mean;
    const SweepReference* mine = reference_of(result, same.mycloth);
    const SweepReference* theirs = reference_of(result, same.bullet);
    if (!mine || !theirs) continue;
    const double smaller = std::min(mine->smallest.rms_mean, theirs->smallest.rms_mean);
    same.fraction = same.discrepancy / smaller;
    if (!(same.fraction <= kSameModelFraction)) continue;
    for (const SweepPoint& p : result.points) {
      if (p.family != same.mycloth || p.failed) continue;
      for (const SweepPoint& q : result.points) {
        if (q.family != same.bullet || q.failed || q.steps != p.steps) continue;
        same.steps.push_back(p.steps);
        same.ratio.push_back(q.cost / p.cost);
        same.error_gap.push_back(std::abs(q.errors.rms_mean - p.errors.rms_mean));
      }
    }
    if (!same.steps.empty()) out.push_back(std::move(same));
  }
  return out;
}

std::string same_model_text(const SweepResult& result, const SameModel& same) {
  const auto lowest = std::min_element(same.ratio.begin(), same.ratio.end()) - same.ratio.begin();
  const auto highest = std::max_element(same.ratio.begin(), same.ratio.end()) - same.ratio.begin();
  const double worst_gap = *std::max_element(same.error_gap.begin(), same.error_gap.end());
  return format_text(
      "%s follows %s's discrete motion (their references %s apart, time-averaged RMS: %.2g "
      "of the smaller ladder error, at most %g): at the same step, so at the same error on "
      "every measure (their rms_mean errors differ by at most %s), %s costs %.3gx (%d steps "
      "per frame) to %.3gx (%d) what %s costs",
      result.families[same.mycloth].name.c_str(), result.families[same.bullet].name.c_str(),
      with_unit(ErrorMeasure::rms_mean, same.discrepancy).c_str(), same.fraction,
      kSameModelFraction, with_unit(ErrorMeasure::rms_mean, worst_gap).c_str(),
      result.families[same.bullet].name.c_str(), same.ratio[lowest], same.steps[lowest],
      same.ratio[highest], same.steps[highest], result.families[same.mycloth].name.c_str());
}

}  // namespace clothcmp
