#pragma once
// The verdicts of a comparison as its outputs show them: summary.json's "refinement"
// section, the terminal's verdict tables and the report's. Every figure that differs is
// shown, at the last frame and in each phase, besides the headline figures.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/verdict/refinement.h"
#include "compare/verdict/tolerance.h"

namespace clothcmp {

// What the verdicts are judged from: the refinements measured and the figures' tolerances.
struct VerdictSources {
  const std::vector<RunRefinement>& refinement;
  const FigureTolerances* tolerances = nullptr;  // null: no verdict is unresolved

  const RunRefinement* run(const std::string& label) const;  // null when not refined
  std::vector<FigureVerdict> at(const PairSeries& pair, const std::vector<MetricsColumn>& columns,
                                std::size_t k) const;
  std::vector<PhaseVerdicts> phases(const PairSeries& pair,
                                    const std::vector<MetricsColumn>& columns) const;
};

// The rule of the verdict in one paragraph (summary.json and the report).
extern const char* const kVerdictRule;

// An error bar as the tables show it: "146 (p 1.02)", "-- (p 0.24, expected 1)",
// "200 (p=1 assumed)", with " twin" when a twin's bar stands for the run's.
std::string bar_text(const MetricsColumn& column, const ErrorBar& bar);

// summary.json's "refinement" section: the rule, each run's ladder (or twin) and its error
// bars of every cross-solver figure at the last frame and in each phase.
nlohmann::json refinement_json(const VerdictSources& sources, const std::vector<PairSeries>& pairs);

// The verdict at the last frame of each pair, for the terminal (the headline figures and
// every figure that differs) and the report (every cross-solver figure); "" without
// refinement.
std::string verdict_table(const VerdictSources& sources, const std::vector<PairSeries>& pairs);
std::string verdict_html(const VerdictSources& sources, const std::vector<PairSeries>& pairs);

}  // namespace clothcmp
