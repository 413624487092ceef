#pragma once
// Error bars from step refinement. Each compared run is run again with its step halved,
// quartered... (and laws that mean the same at every step), and every cross-solver figure
// gets, for each of its two runs:
//   d1 = the figure between the run and its step halved (the self-difference),
//   d2 = the same between the step halved and quartered,
//   p  = log2(d1 / d2), the observed order of convergence (observed_order.h),
//   e  = Fs d1 / (1 - 2^-p), the Richardson estimate of the error left at the run's own
//        step (u_h - u* ~ C h^p, so u_h - u_{h/2} ~ (1 - 2^-p) C h^p), with Roache's factor
//        of safety of the grid convergence index: Fs = 1.25 with an observed order, 3 with
//        one refinement and the order assumed (Roache 1998, Verification and Validation in
//        Computational Science and Engineering).
// The rule of the verdict: by the triangle inequality the converged runs A*, B* are at
// least gap - e_A - e_B apart, so a gap counts as a difference between the models only when
// it exceeds e_A + e_B. When p is far from the integrator's order (contact, the cap, folds),
// the runs are not in the asymptotic range: no error bar is given, and the verdict on that
// figure is "inconclusive" instead of a misleading number.
#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "compare/comparison/compare.h"
#include "compare/run/solvers.h"
#include "compare/verdict/observed_order.h"

namespace clothcmp {

// Which runs a comparison simulates: the compared runs, then their refinements.
struct RefinementPlan {
  std::vector<PreparedRun> runs;  // runs[0, compared) are the compared runs
  std::size_t compared = 0;
  // Per compared run: its ladder of indices into runs, coarsest (the run itself) first.
  std::vector<std::vector<std::size_t>> ladders;
};

// Every compared run with `refine` levels of its own (RunSpec::refine) or else
// `default_levels`. Throws BadInput when a refined run's label is taken.
RefinementPlan plan_refinement(std::vector<PreparedRun> compared, int default_levels);

// Roache's factors of safety (above): with an observed order, and with the order assumed.
inline constexpr double kObservedOrderSafety = 1.25;
inline constexpr double kAssumedOrderSafety = 3.0;

struct ErrorBar {
  int levels = 0;  // differences measured: 0 no error bar, 1 d1 only, 2 d1 and d2
  double self_difference = std::numeric_limits<double>::quiet_NaN();  // d1
  double next_difference = std::numeric_limits<double>::quiet_NaN();  // d2
  double observed_order = std::numeric_limits<double>::quiet_NaN();   // p, with 2 levels
  int expected_order = 1;
  // Two levels: p within kOrderTolerance of the expected order. One level: assumed (the
  // estimate then uses the expected order, and says so).
  bool asymptotic = false;
  bool order_assumed = false;
  double estimate =
      std::numeric_limits<double>::quiet_NaN();  // e (m or J...); NaN unless asymptotic
};

// The error bar from the differences of one figure along a ladder: d1 and d2 as measured
// (signed for a difference of a run's own figure; the order needs d1 and d2 of one sign).
ErrorBar error_bar(int levels, double d1, double d2, int expected_order);

enum class Verdict { differ, within_error, inconclusive, no_error_bar };
std::string_view verdict_name(Verdict verdict);

struct GapVerdict {
  double gap = std::numeric_limits<double>::quiet_NaN();  // |figure| of the pair
  Verdict verdict = Verdict::no_error_bar;
  std::string why;  // one line: the rule as applied, or what keeps the verdict out
};
// `unit`: how the reasons show the figure's values.
GapVerdict gap_verdict(double gap, const ErrorBar& a, const ErrorBar& b, std::string_view a_label,
                       std::string_view b_label, const FigureUnit& unit = kMetres);

// One compared run's refinement, measured.
struct RunRefinement {
  std::string label;
  std::vector<std::string> levels;  // the refined runs' labels, step halved first
  int expected_order = 1;
  std::vector<PairSeries> steps;  // steps[l]: level l against level l + 1 (level 0 = the run)
  std::string failure;            // a refined run that failed, and when
};

// Runs `all` (simulated in plan order) compare level against level along every ladder.
std::vector<RunRefinement> measure_refinement(const RefinementPlan& plan,
                                              const std::vector<SampledRun>& all, int threads);

// The error bar of one metrics column of a run at frame index k (k < the frames of its
// refinement pairs; otherwise no error bar).
ErrorBar column_error_bar(const RunRefinement& run, const MetricsColumn& column, std::size_t k);

// Whether a metrics column is a cross-solver figure that gets error bars: a pair figure
// (a distance between the two runs) or the difference of a run figure.
bool has_error_bar(const MetricsColumn& column);

// For each pair (runs[0] against runs[r], r >= 1) and each cross-solver column at frame
// index k: the two error bars and the verdict.
struct FigureVerdict {
  const MetricsColumn* column = nullptr;
  ErrorBar a, b;
  GapVerdict verdict;
};
std::vector<FigureVerdict> pair_verdicts(const PairSeries& pair, const RunRefinement* a,
                                         const RunRefinement* b,
                                         const std::vector<MetricsColumn>& columns, std::size_t k);

// The phases of a pair's run a (fall, impact, settling, rest: core/shape_figures.h's
// run_phases on its kinetic energy and contact), each judged at its last frame.
struct PhaseVerdicts {
  std::string phase;                        // "fall", "impact", "settling", "rest"
  std::size_t first = 0, last = 0;          // frame indices of the pair, inclusive
  double start_time = 0.0, end_time = 0.0;  // s
  std::vector<FigureVerdict> verdicts;      // at `last`
};
std::vector<PhaseVerdicts> phase_verdicts(const PairSeries& pair, const RunRefinement* a,
                                          const RunRefinement* b,
                                          const std::vector<MetricsColumn>& columns);

// The figures the terminal's verdict shows: the shown pair figures and the differences of
// the run figures of the cloth's shape and of what it lost (centre-of-mass height, drape
// coefficient, contact, dissipated energy), which, like every run figure, are
// fold-insensitive.
bool headline_verdict_figure(const MetricsColumn& column);

// One line for a pair: on which converged figures the two models differ or agree, and
// which figures gave no verdict. Built only on figures in the asymptotic range.
std::string pair_conclusion(const std::vector<FigureVerdict>& verdicts);

// The refinement runs' self-differences for refinement.csv (metrics.csv's layout, one row
// per frame and level pair).
std::vector<PairSeries> refinement_pairs(const std::vector<RunRefinement>& refinement);

// summary.json's "refinement" section: the rule, each run's ladder and its error bars of
// every cross-solver figure at the last frame.
nlohmann::json refinement_json(const std::vector<RunRefinement>& refinement,
                               const std::vector<PairSeries>& pairs);

// The verdict at the last frame of each pair, for the terminal (shown figures) and the report
// (every cross-solver figure); "" without refinement.
std::string verdict_table(const std::vector<RunRefinement>& refinement,
                          const std::vector<PairSeries>& pairs);
std::string verdict_html(const std::vector<RunRefinement>& refinement,
                         const std::vector<PairSeries>& pairs);

}  // namespace clothcmp
