#pragma once
// `compare --matched`: mycloth running the model of Bullet's deformable path as closely as
// our code can, so that what is left between the two is solver error and the terms our
// code cannot match, and a decomposition of the gap between CS184's model and Bullet's:
// from the matched model, one CS184 term at a time switched back on.
//
// The deformable path is symplectic Euler with an absolute drag v' = (1 - drag)(v + a h)
// (docs/bullet-mapping.md), Hooke springs with the Model's ks, no stretch limit, no
// self-collision and node contacts on velocities with Coulomb friction. mycloth matches it
// with integrator=symplectic_euler (the same recurrence, keep = 1 - drag),
// deformation_cap=false, self_collision=false, the per-second damping law and
// contact_rule=bullet_deformable (mycloth/collide_bullet.cpp: Bullet's rule on the exact
// sphere and plane; Bullet reads them from its sparse SDF, which the matched run does not
// reproduce). The classic path is position-based (kLST per pass), which no mycloth
// integrator is, so it has no matched model.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/verdict/refinement.h"
#include "core/run_spec.h"

namespace clothcmp {

// A gap below this fraction of both runs' step errors (self-differences, or a sweep's
// smallest ladder errors): the two follow one discrete motion (the same model and step,
// apart from rounding and a solver's tolerance).
inline constexpr double kSameModelFraction = 0.01;

// A CS184 term the matched model switches off, and the mycloth options that switch it on.
struct ModelTerm {
  std::string_view name;         // "cap", e.g. in labels: mycloth-matched+cap
  std::string_view description;  // for the report
  std::vector<std::pair<std::string, nlohmann::json>> options;
  // The run this term is added to, whose gap its contribution is measured from: "" for
  // mycloth-matched, else an earlier term's name (the per-step friction law and Verlet
  // need CS184's collision rule, so they add to that term's run).
  std::string_view base;
};
// The deformation cap, the per-step damping law, CS184's collision rule, that rule with its
// per-step friction law, and CS184's Verlet integrator (with CS184's rule, the one Verlet
// can run), in that order.
const std::vector<ModelTerm>& cs184_terms();

// The runs --matched adds: "mycloth-matched" (the deformable path's model), then
// "mycloth-matched+<term>" for each term. `refine` levels for the matched run itself
// (its error bar), none for the term runs.
std::vector<RunSpec> matched_specs(int refine);

// The gap at a few times between the Bullet deformable run and the matched run, and each
// term's contribution (the gap with that term on, minus the matched gap), for each figure.
struct MatchedFigure {
  std::string name;  // metrics column, e.g. "rms"
  std::string label;
  FigureUnit unit;
  std::vector<double> matched_gap;            // per time
  std::vector<std::vector<double>> term_gap;  // [term][time]
};
// The gap of the run term `t`'s contribution is measured from, at time index i: the
// matched run's, or that of the term named by its `base`.
double base_gap(const MatchedFigure& figure, std::size_t t, std::size_t i);

struct MatchedReport {
  std::string bullet;         // the Bullet deformable run's label
  std::vector<double> times;  // s, the frames the table shows
  std::vector<std::int64_t> frames;
  std::vector<MatchedFigure> figures;
  // The verdict on the matched gap at the last frame of each figure, from both runs' error
  // bars.
  std::vector<std::pair<std::string, GapVerdict>> verdicts;
  std::string summary;  // one line: within error, or the term that keeps it out
};

// `pairs` are the Bullet deformable run against the matched run (first) and each term run
// (cs184_terms() order); times: 1 s and the last frame (those the run reaches).
MatchedReport matched_report(const std::vector<PairSeries>& pairs,
                             const std::vector<RunRefinement>& refinement);

nlohmann::json matched_json(const MatchedReport& report);
std::string matched_table(const MatchedReport& report);  // terminal
std::string matched_html(const MatchedReport& report);   // report section, id "matched"

}  // namespace clothcmp
