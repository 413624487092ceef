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
#include "compare/verdict/tolerance.h"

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
  // Set when the bar is a twin's (RunRefinement::twin): its label, and how far the twin is
  // from the run at this frame.
  std::string twin;
  double twin_gap = std::numeric_limits<double>::quiet_NaN();
  // A twin's bar without levels: the twin was not close enough at this frame (twin_gap not
  // below kTwinFraction of its d1), so the run has no bar here.
  bool twin_refused() const { return !twin.empty() && levels == 0; }
};

// The error bar from the differences of one figure along a ladder: d1 and d2 as measured
// (signed for a difference of a run's own figure; the order needs d1 and d2 of one sign).
ErrorBar error_bar(int levels, double d1, double d2, int expected_order);

// differ: gap > e_a + e_b. within_error: gap <= e_a + e_b <= the figure's tolerance
// (an informative agreement). unresolved: gap <= e_a + e_b but the bars are wider than the
// tolerance, so they could hide a difference that matters. inconclusive: a run is not in
// the asymptotic range. no_error_bar: a run was not refined.
enum class Verdict { differ, within_error, unresolved, inconclusive, no_error_bar };
std::string_view verdict_name(Verdict verdict);

struct GapVerdict {
  double gap = std::numeric_limits<double>::quiet_NaN();         // |figure| of the pair
  double resolution = std::numeric_limits<double>::quiet_NaN();  // e_a + e_b when both exist
  double tolerance = std::numeric_limits<double>::infinity();    // the figure's
  Verdict verdict = Verdict::no_error_bar;
  std::string why;  // one line: the rule as applied, or what keeps the verdict out
};
// `unit`: how the reasons show the figure's values; `tolerance` (SI): an agreement with
// bars wider than it is unresolved.
GapVerdict gap_verdict(double gap, const ErrorBar& a, const ErrorBar& b, std::string_view a_label,
                       std::string_view b_label, const FigureUnit& unit = kMetres,
                       double tolerance = std::numeric_limits<double>::infinity());
// The verdict as the tables show it: "unresolved (bars +-146 mm)" for unresolved.
std::string verdict_text(const GapVerdict& verdict, const FigureUnit& unit);

// One compared run's refinement, measured.
struct RunRefinement {
  std::string label;
  std::vector<std::string> levels;  // the refined runs' labels, step halved first
  int expected_order = 1;
  std::vector<PairSeries> steps;  // steps[l]: level l against level l + 1 (level 0 = the run)
  std::string failure;            // a refined run that failed, and when
  // On a scene with planes, when the refined runs' plane contacts are not those of the run
  // (or not step-consistent themselves): what the self-differences mix with step error.
  std::string plane_note;
  // A twin stands in for the run's own refinement: a cheaper run of the same discrete
  // model (the matched mycloth run for bullet-deformable) whose ladder `steps` are. The
  // twin's bar is the run's at a frame only where twin_gap (the run against the twin, at
  // the run's step) is below kTwinFraction of the twin's self-difference d1.
  std::string twin;
  PairSeries twin_gap;
};

// How close a twin must follow the run, as a fraction of its own self-difference, for its
// error bar to stand for the run's.
inline constexpr double kTwinFraction = 0.01;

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
// `tolerances` null: every figure's tolerance infinite (no verdict is unresolved).
std::vector<FigureVerdict> pair_verdicts(const PairSeries& pair, const RunRefinement* a,
                                         const RunRefinement* b,
                                         const std::vector<MetricsColumn>& columns, std::size_t k,
                                         const FigureTolerances* tolerances = nullptr);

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
                                          const std::vector<MetricsColumn>& columns,
                                          const FigureTolerances* tolerances = nullptr);

// The figures the terminal's verdict shows: the shown pair figures and the differences of
// the run figures of the cloth's shape and of what it lost (centre-of-mass height, drape
// coefficient, contact, dissipated energy), which, like every run figure, are
// fold-insensitive.
bool headline_verdict_figure(const MetricsColumn& column);

// One line for a pair: every figure on which the two models differ beyond their bars
// (energies included), then the headline figures that agree within informative bars, those
// unresolved (bars wider than the tolerance) and those with no verdict.
std::string pair_conclusion(const std::vector<FigureVerdict>& verdicts);

// The refinement runs' self-differences for refinement.csv (metrics.csv's layout, one row
// per frame and level pair).
std::vector<PairSeries> refinement_pairs(const std::vector<RunRefinement>& refinement);

}  // namespace clothcmp
