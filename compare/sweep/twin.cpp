#include "compare/sweep/twin.h"

#include <cmath>

#include "compare/sweep/result.h"
#include "compare/verdict/refinement.h"
#include "core/text.h"

namespace clothcmp {

std::vector<SweepTwin> sweep_twins(const SweepGrid& grid, const std::vector<RunOutcome>& outcomes,
                                   const Model& model) {
  std::vector<SweepTwin> out;
  for (std::size_t f = 0; f < grid.families.size(); ++f) {
    const auto [own, twin] = grid.twin_runs(static_cast<int>(f));
    if (own < 0 || twin < 0) continue;
    SweepTwin t;
    t.bullet = static_cast<int>(f);
    t.mycloth = grid.families[f].twin;
    t.steps = grid.families[f].reference_steps;
    const RunOutcome& b = outcomes[own];
    const RunOutcome& m = outcomes[twin];
    if (!b.failed && !m.failed) {
      ErrorAccumulator acc(model, &m.frames);
      for (std::size_t k = 0; k < b.frames.size(); ++k)
        acc.add(static_cast<std::int64_t>(k), b.frames[k]);
      t.gap = acc.finish();
      t.self_difference = m.errors;
      t.fraction = t.gap.rms_mean / t.self_difference.rms_mean;
      t.follows = t.fraction <= kTwinFraction;
    }
    out.push_back(t);
  }
  return out;
}

std::string twin_summary(const SweepResult& result, const SweepTwin& twin) {
  const std::string& bullet = result.families[twin.bullet].name;
  const std::string& mycloth = result.families[twin.mycloth].name;
  const SweepReference* ref = reference_of(result, twin.bullet);
  const std::string outcome =
      twin.follows
          ? "it follows, so " + bullet + "'s errors are against " + mycloth + "'s reference"
          : bullet + " is left out: the twin does not stand for it";
  return format_text(
      "at %d steps per frame %s is %s from %s (rms_mean), %.2g of its own error there (%s "
      "against its reference at %d), at most %g: %s",
      twin.steps, mycloth.c_str(), with_unit(ErrorMeasure::rms_mean, twin.gap.rms_mean).c_str(),
      bullet.c_str(), twin.fraction,
      with_unit(ErrorMeasure::rms_mean, twin.self_difference.rms_mean).c_str(),
      ref ? ref->steps : 0, kTwinFraction, outcome.c_str());
}

nlohmann::json twins_json(const SweepResult& result) {
  const auto number = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  nlohmann::json out = nlohmann::json::array();
  for (const SweepTwin& t : result.twins) {
    const SweepReference* ref = reference_of(result, t.bullet);
    out.push_back({{"bullet", result.families[t.bullet].name},
                   {"twin", result.families[t.mycloth].name},
                   {"steps_per_frame", t.steps},
                   {"gap_rms_mean", number(t.gap.rms_mean)},
                   {"twin_self_difference_rms_mean", number(t.self_difference.rms_mean)},
                   {"fraction", number(t.fraction)},
                   {"rule_fraction", kTwinFraction},
                   {"follows", t.follows},
                   {"reference_label", ref ? nlohmann::json(ref->label) : nlohmann::json(nullptr)},
                   {"reference_steps_per_frame", ref ? ref->steps : 0}});
  }
  return out;
}

}  // namespace clothcmp
