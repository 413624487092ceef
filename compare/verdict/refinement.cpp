#include "compare/verdict/refinement.h"

#include <cmath>
#include <cstdio>
#include <optional>
#include <set>

#include "core/shape_figures.h"
#include "core/text.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

RefinementPlan plan_refinement(std::vector<PreparedRun> compared, int default_levels) {
  RefinementPlan plan;
  plan.compared = compared.size();
  plan.runs = std::move(compared);
  std::set<std::string> labels;
  for (const PreparedRun& run : plan.runs) labels.insert(run.label());
  for (std::size_t i = 0; i < plan.compared; ++i) {
    plan.ladders.push_back({i});
    const int levels = plan.runs[i].spec.refine >= 0 ? plan.runs[i].spec.refine : default_levels;
    for (int level = 1; level <= levels; ++level) {
      const PreparedRun& base = plan.runs[i];
      const RunSpec spec = refined_spec(base, 1 << level);
      PreparedRun refined = prepare_run(spec, base.scene);
      refined.model = base.model;  // the same mesh, springs and masses: only the step differs
      if (!labels.insert(refined.label()).second) {
        throw BadInput(base.spec.origin + ": the refinement of " + base.label() +
                       " is labelled \"" + refined.label() +
                       "\", which another run has; rename that run");
      }
      plan.ladders[i].push_back(plan.runs.size());
      plan.runs.push_back(std::move(refined));
    }
  }
  return plan;
}

ErrorBar error_bar(int levels, double d1, double d2, int expected_order) {
  ErrorBar bar;
  bar.expected_order = expected_order;
  if (levels < 1 || !std::isfinite(d1)) return bar;
  bar.levels = 1;
  bar.self_difference = d1;
  const double a1 = std::abs(d1);
  if (levels < 2 || !std::isfinite(d2)) {
    bar.order_assumed = true;
    bar.asymptotic = true;
    bar.estimate = kAssumedOrderSafety * a1 / (1.0 - std::exp2(-expected_order));
    return bar;
  }
  bar.levels = 2;
  bar.next_difference = d2;
  const double a2 = std::abs(d2);
  if (a1 == 0.0 && a2 == 0.0) {  // the figure does not move with the step at all
    bar.asymptotic = true;
    bar.estimate = 0.0;
    return bar;
  }
  if (a2 == 0.0 || a1 == 0.0 || (d1 < 0.0) != (d2 < 0.0)) return bar;  // no order
  bar.observed_order = observed_order(std::log2(a1 / a2), 1.0);        // log2 of the step ratio 2
  bar.asymptotic = at_expected_order(bar.observed_order, expected_order);
  if (bar.asymptotic) {
    bar.estimate = kObservedOrderSafety * a1 / (1.0 - std::exp2(-bar.observed_order));
  }
  return bar;
}

std::string_view verdict_name(Verdict verdict) {
  switch (verdict) {
    case Verdict::differ:
      return "differ";
    case Verdict::within_error:
      return "within error";
    case Verdict::unresolved:
      return "unresolved";
    case Verdict::inconclusive:
      return "inconclusive";
    case Verdict::no_error_bar:
      return "no error bar";
  }
  return "";
}

GapVerdict gap_verdict(double gap, const ErrorBar& a, const ErrorBar& b, std::string_view a_label,
                       std::string_view b_label, const FigureUnit& unit, double tolerance) {
  GapVerdict v;
  v.gap = std::abs(gap);
  v.tolerance = tolerance;
  const auto name = [&](const ErrorBar& bar) { return &bar == &a ? a_label : b_label; };
  for (const ErrorBar* bar : {&a, &b}) {
    if (bar->twin_refused()) {
      v.verdict = Verdict::no_error_bar;
      v.why = std::string(name(*bar)) + "'s twin " + bar->twin + " is " +
              shown_with_unit(unit, std::abs(bar->twin_gap)) + " from it here, not below " +
              format_text("%g", kTwinFraction) + " of the twin's self-difference " +
              shown_with_unit(unit, std::abs(bar->self_difference)) + ": no error bar";
      return v;
    }
    if (bar->levels == 0) {
      v.verdict = Verdict::no_error_bar;
      v.why = std::string(name(*bar)) + " has no refinement at this frame";
      return v;
    }
  }
  for (const ErrorBar* bar : {&a, &b}) {
    if (!bar->asymptotic) {
      v.verdict = Verdict::inconclusive;
      v.why = std::string(name(*bar)) + " is not in the asymptotic range: " +
              (std::isnan(bar->observed_order)
                   ? std::string("its differences d1, d2 give no order")
                   : format_text("observed order %.2f, expected %d", bar->observed_order,
                                 bar->expected_order)) +
              "; halving its step moves it by " +
              shown_with_unit(unit, std::abs(bar->self_difference));
      return v;
    }
  }
  const double combined = a.estimate + b.estimate;
  if (!std::isfinite(v.gap)) {
    v.verdict = Verdict::no_error_bar;
    v.why = "the gap is not finite";
    return v;
  }
  v.resolution = combined;
  v.verdict = v.gap > combined       ? Verdict::differ
              : combined > tolerance ? Verdict::unresolved
                                     : Verdict::within_error;
  v.why = "gap " + shown_with_unit(unit, v.gap) + (v.gap > combined ? " > " : " <= ") +
          "e_a + e_b = " + shown_with_unit(unit, combined);
  if (v.verdict == Verdict::unresolved) {
    v.why += ", wider than the figure's tolerance " + shown_with_unit(unit, tolerance) +
             ": the bars could hide a difference that matters";
  }
  if (a.order_assumed || b.order_assumed) v.why += " (an order assumed: one refinement level)";
  for (const ErrorBar* bar : {&a, &b}) {
    if (!bar->twin.empty())
      v.why += " (" + std::string(name(*bar)) + "'s bar: its twin " + bar->twin + ")";
  }
  return v;
}

std::string verdict_text(const GapVerdict& verdict, const FigureUnit& unit) {
  std::string text(verdict_name(verdict.verdict));
  if (verdict.verdict == Verdict::unresolved) {
    text += " (bars +-" + shown_with_unit(unit, verdict.resolution) + ")";
  }
  return text;
}

namespace {

// What a run's refinement on planes mixes with its step error (RunRefinement::plane_note).
std::string plane_note(const PreparedRun& run, const PreparedRun& refined) {
  if (run.model == nullptr || run.model->planes.empty()) return {};
  const std::optional<bool> base = step_consistent_plane_contact(run);
  const std::optional<bool> halved = step_consistent_plane_contact(refined);
  if (halved == false) {
    return "its refined runs' plane contacts are not step-consistent (a resting point hops, "
           "and friction acts on fewer steps as the step shrinks): its bars on the plane mix "
           "step error with changed physics";
  }
  if (base == false && halved == true) {
    return "its refined runs keep a point resting on the plane in contact "
           "(plane_contact=resting), which CS184's crossing rule does not: its d1 includes "
           "that change of rule";
  }
  return {};
}

}  // namespace

std::vector<RunRefinement> measure_refinement(const RefinementPlan& plan,
                                              const std::vector<SampledRun>& all, int threads) {
  std::vector<RunRefinement> refinement;
  for (std::size_t i = 0; i < plan.compared; ++i) {
    const std::vector<std::size_t>& ladder = plan.ladders[i];
    RunRefinement& run = refinement.emplace_back();
    run.label = plan.runs[i].label();
    run.expected_order = expected_order(plan.runs[i]);
    for (std::size_t l = 1; l < ladder.size(); ++l) {
      const SampledRun& refined = all[ladder[l]];
      run.levels.push_back(refined.record.label);
      const Failure& f = refined.record.failure;
      if (f.failed && run.failure.empty()) {
        run.failure =
            refined.record.label + format_text(" stopped at t = %.6f s: ", f.time) + f.reason;
      }
    }
    if (ladder.size() > 1) run.plane_note = plane_note(plan.runs[i], plan.runs[ladder[1]]);
    for (std::size_t l = 0; l + 1 < ladder.size(); ++l) {
      const SampledRun& coarse = all[ladder[l]];
      const std::vector<SampledRun> two = {coarse, all[ladder[l + 1]]};
      std::vector<PairSeries> pair = compare_runs(*coarse.model, two, threads);
      run.steps.push_back(std::move(pair.front()));
    }
  }
  return refinement;
}

ErrorBar column_error_bar(const RunRefinement& run, const MetricsColumn& column, std::size_t k) {
  int levels = 0;
  double d[2] = {kNaN, kNaN};
  for (std::size_t l = 0; l < 2 && l < run.steps.size(); ++l) {
    if (k >= run.steps[l].metrics.size()) break;
    d[l] = column.value(pair_frame(run.steps[l], k));
    ++levels;
  }
  ErrorBar bar = error_bar(levels, d[0], d[1], run.expected_order);
  if (run.twin.empty() || levels == 0) return bar;
  bar.twin = run.twin;
  bar.twin_gap = k < run.twin_gap.metrics.size() ? column.value(pair_frame(run.twin_gap, k)) : kNaN;
  if (!(std::abs(bar.twin_gap) <= kTwinFraction * std::abs(bar.self_difference))) {
    ErrorBar refused;
    refused.expected_order = bar.expected_order;
    refused.self_difference = bar.self_difference;
    refused.twin = bar.twin;
    refused.twin_gap = bar.twin_gap;
    return refused;
  }
  return bar;
}

bool has_error_bar(const MetricsColumn& column) {
  if (column.text().is_index) return false;
  return column.of == Of::pair || column.of == Of::difference ||
         column.of == Of::relative_difference;
}

std::vector<FigureVerdict> pair_verdicts(const PairSeries& pair, const RunRefinement* a,
                                         const RunRefinement* b,
                                         const std::vector<MetricsColumn>& columns, std::size_t k,
                                         const FigureTolerances* tolerances) {
  std::vector<FigureVerdict> verdicts;
  if (k >= pair.metrics.size()) return verdicts;
  const PairFrame frame = pair_frame(pair, k);
  for (const MetricsColumn& column : columns) {
    if (!has_error_bar(column)) continue;
    FigureVerdict& v = verdicts.emplace_back();
    v.column = &column;
    if (a) v.a = column_error_bar(*a, column, k);
    if (b) v.b = column_error_bar(*b, column, k);
    v.verdict =
        gap_verdict(column.value(frame), v.a, v.b, pair.a, pair.b, column.unit(),
                    tolerances ? tolerances->of(column) : std::numeric_limits<double>::infinity());
  }
  return verdicts;
}

std::vector<PhaseVerdicts> phase_verdicts(const PairSeries& pair, const RunRefinement* a,
                                          const RunRefinement* b,
                                          const std::vector<MetricsColumn>& columns,
                                          const FigureTolerances* tolerances) {
  std::vector<PhaseVerdicts> result;
  if (pair.metrics.empty()) return result;
  const auto run_a = [&pair](std::size_t k) -> const StateMetrics& { return pair.metrics[k].a; };
  for (const auto& [name, range] : state_phases(pair.times, run_a)) {
    PhaseVerdicts& phase = result.emplace_back();
    phase.phase = name;
    phase.first = static_cast<std::size_t>(range.begin);
    phase.last = static_cast<std::size_t>(range.end - 1);
    phase.start_time = pair.times[phase.first];
    phase.end_time = pair.times[phase.last];
    phase.verdicts = pair_verdicts(pair, a, b, columns, phase.last, tolerances);
  }
  return result;
}

bool headline_verdict_figure(const MetricsColumn& column) {
  if (column.of == Of::pair) return column.pair->shown;
  if (column.of != Of::difference) return false;
  const std::string_view row = column.run.row->text.name;
  return row == "centre_height" || row == "drape_coefficient" || row == "dissipated" ||
         row == "contact_sphere{}" || row == "contact_plane{}";
}

std::string pair_conclusion(const std::vector<FigureVerdict>& verdicts) {
  std::vector<std::string> differ, within, unresolved, open;
  for (const FigureVerdict& v : verdicts) {
    const FigureUnit unit = v.column->unit();
    if (v.verdict.verdict == Verdict::differ) {  // every figure: a difference is never dropped
      differ.push_back(v.column->name + " (" + shown_number(unit, v.verdict.gap) + " > " +
                       shown_number(unit, v.verdict.resolution) + " " + std::string(unit.shown) +
                       ")");
      continue;
    }
    if (!headline_verdict_figure(*v.column)) continue;
    switch (v.verdict.verdict) {
      case Verdict::within_error:
        within.push_back(v.column->name);
        break;
      case Verdict::unresolved:
        unresolved.push_back(v.column->name + " (bars +-" +
                             shown_number(unit, v.verdict.resolution) + " " +
                             std::string(unit.shown) + ")");
        break;
      default:
        open.push_back(v.column->name);
    }
  }
  std::string text;
  const auto add = [&text](const std::vector<std::string>& names, const char* what) {
    if (!names.empty()) text += (text.empty() ? "" : "; ") + std::string(what) + join(names);
  };
  add(differ, "the models differ beyond the error bars in ");
  add(within, "no difference beyond the error bars in ");
  add(unresolved, "unresolved (bars wider than the tolerance) in ");
  add(open, "no verdict (not converged) on ");
  if (text.empty()) text = "no verdict: no figure has an error bar";
  return text;
}

std::vector<PairSeries> refinement_pairs(const std::vector<RunRefinement>& refinement) {
  std::vector<PairSeries> pairs;
  for (const RunRefinement& run : refinement) {
    pairs.insert(pairs.end(), run.steps.begin(), run.steps.end());
  }
  return pairs;
}

}  // namespace clothcmp
