#include "compare/verdict/refinement.h"

#include <cmath>
#include <cstdio>
#include <set>

#include "compare/draw/html.h"
#include "core/shape_figures.h"
#include "core/text.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

constexpr const char* kRule =
    "each run again with its step halved and quartered (per-second damping and friction); "
    "d1 = the figure between the run and its step halved, d2 = between halved and quartered, "
    "observed order p = log2(d1/d2), error estimate e = Fs d1/(1 - 2^-p) (Richardson, with "
    "Roache's factor of safety Fs = 1.25, or 3 when p is assumed). A gap "
    "between two runs counts as a difference of their models when it exceeds e_a + e_b (the "
    "converged runs are then at least gap - e_a - e_b apart). When p is more than 0.5 from "
    "the integrator's order the runs are not in the asymptotic range (contact, the cap, "
    "folds): no error bar, verdict inconclusive. With one refinement p is assumed.";

const RunRefinement* find_run(const std::vector<RunRefinement>& refinement,
                              const std::string& label) {
  for (const RunRefinement& run : refinement) {
    if (run.label == label) return &run;
  }
  return nullptr;
}

// A value shown in the figure's unit, e.g. "12.3".
std::string shown(const MetricsColumn& column, double value) {
  return format_text("%.3g", column.unit().scale * value);
}

std::string bar_text(const MetricsColumn& column, const ErrorBar& bar) {
  if (bar.levels == 0) return "--";
  if (bar.order_assumed) {
    return shown(column, bar.estimate) + " (p=" + std::to_string(bar.expected_order) + " assumed)";
  }
  if (!bar.asymptotic) {
    return std::isnan(bar.observed_order)
               ? "-- (no order)"
               : format_text("-- (p %.2f, expected %d)", bar.observed_order, bar.expected_order);
  }
  return shown(column, bar.estimate) + format_text(" (p %.2f)", bar.observed_order);
}

nlohmann::json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

nlohmann::json bar_json(const ErrorBar& bar) {
  return {{"levels", bar.levels},
          {"d1", number_or_null(bar.self_difference)},
          {"d2", number_or_null(bar.next_difference)},
          {"observed_order", number_or_null(bar.observed_order)},
          {"expected_order", bar.expected_order},
          {"order_assumed", bar.order_assumed},
          {"asymptotic", bar.asymptotic},
          {"estimate", number_or_null(bar.estimate)}};
}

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
    case Verdict::inconclusive:
      return "inconclusive";
    case Verdict::no_error_bar:
      return "no error bar";
  }
  return "";
}

GapVerdict gap_verdict(double gap, const ErrorBar& a, const ErrorBar& b, std::string_view a_label,
                       std::string_view b_label, const FigureUnit& unit) {
  const auto in_unit = [&unit](double x) {
    return format_text("%.3g ", unit.scale * x) + std::string(unit.shown);
  };
  GapVerdict v;
  v.gap = std::abs(gap);
  const auto name = [&](const ErrorBar& bar) { return &bar == &a ? a_label : b_label; };
  for (const ErrorBar* bar : {&a, &b}) {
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
              "; halving its step moves it by " + in_unit(std::abs(bar->self_difference));
      return v;
    }
  }
  const double combined = a.estimate + b.estimate;
  if (!std::isfinite(v.gap)) {
    v.verdict = Verdict::no_error_bar;
    v.why = "the gap is not finite";
    return v;
  }
  v.verdict = v.gap > combined ? Verdict::differ : Verdict::within_error;
  v.why = "gap " + in_unit(v.gap) + (v.gap > combined ? " > " : " <= ") +
          "e_a + e_b = " + in_unit(combined);
  if (a.order_assumed || b.order_assumed) v.why += " (an order assumed: one refinement level)";
  return v;
}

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
  return error_bar(levels, d[0], d[1], run.expected_order);
}

bool has_error_bar(const MetricsColumn& column) {
  if (column.text().is_index) return false;
  return column.of == Of::pair || column.of == Of::difference ||
         column.of == Of::relative_difference;
}

std::vector<FigureVerdict> pair_verdicts(const PairSeries& pair, const RunRefinement* a,
                                         const RunRefinement* b,
                                         const std::vector<MetricsColumn>& columns, std::size_t k) {
  std::vector<FigureVerdict> verdicts;
  if (k >= pair.metrics.size()) return verdicts;
  const PairFrame frame = pair_frame(pair, k);
  for (const MetricsColumn& column : columns) {
    if (!has_error_bar(column)) continue;
    FigureVerdict& v = verdicts.emplace_back();
    v.column = &column;
    if (a) v.a = column_error_bar(*a, column, k);
    if (b) v.b = column_error_bar(*b, column, k);
    v.verdict = gap_verdict(column.value(frame), v.a, v.b, pair.a, pair.b, column.unit());
  }
  return verdicts;
}

std::vector<PhaseVerdicts> phase_verdicts(const PairSeries& pair, const RunRefinement* a,
                                          const RunRefinement* b,
                                          const std::vector<MetricsColumn>& columns) {
  std::vector<PhaseVerdicts> result;
  if (pair.metrics.empty()) return result;
  std::vector<double> kinetic, contact;
  for (const PairMetrics& m : pair.metrics) {
    kinetic.push_back(m.a.energies.kinetic);
    double touching = 0.0;
    for (const double f : m.a.sphere_contact) touching += f;
    for (const double f : m.a.plane_contact) touching += f;
    contact.push_back(touching);
  }
  const RunPhases phases = run_phases(pair.times, kinetic, contact);
  const std::pair<const char*, FrameRange> named[] = {{"fall", phases.fall},
                                                      {"impact", phases.impact},
                                                      {"settling", phases.settling},
                                                      {"rest", phases.rest}};
  for (const auto& [name, range] : named) {
    if (range.empty()) continue;
    PhaseVerdicts& phase = result.emplace_back();
    phase.phase = name;
    phase.first = static_cast<std::size_t>(range.begin);
    phase.last = static_cast<std::size_t>(range.end - 1);
    phase.start_time = pair.times[phase.first];
    phase.end_time = pair.times[phase.last];
    phase.verdicts = pair_verdicts(pair, a, b, columns, phase.last);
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
  std::vector<std::string> differ, within, open;
  for (const FigureVerdict& v : verdicts) {
    if (!headline_verdict_figure(*v.column)) continue;
    switch (v.verdict.verdict) {
      case Verdict::differ:
        differ.push_back(v.column->name);
        break;
      case Verdict::within_error:
        within.push_back(v.column->name);
        break;
      default:
        open.push_back(v.column->name);
    }
  }
  const auto list = [](const std::vector<std::string>& names) {
    std::string text;
    for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
    return text;
  };
  std::string text;
  if (!differ.empty()) text = "the models differ beyond the error bars in " + list(differ);
  if (!within.empty()) {
    text += (text.empty() ? "" : "; ") + std::string("no difference beyond the error bars in ") +
            list(within);
  }
  if (differ.empty() && within.empty()) text = "no verdict: no figure has converged";
  if (!open.empty()) text += "; no verdict (not converged) on " + list(open);
  return text;
}

std::vector<PairSeries> refinement_pairs(const std::vector<RunRefinement>& refinement) {
  std::vector<PairSeries> pairs;
  for (const RunRefinement& run : refinement) {
    pairs.insert(pairs.end(), run.steps.begin(), run.steps.end());
  }
  return pairs;
}

nlohmann::json refinement_json(const std::vector<RunRefinement>& refinement,
                               const std::vector<PairSeries>& pairs) {
  nlohmann::json j = {{"rule", kRule}, {"order_tolerance", kOrderTolerance}};
  j["runs"] = nlohmann::json::array();
  j["pairs"] = nlohmann::json::array();
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  for (const RunRefinement& run : refinement) {
    j["runs"].push_back(
        {{"label", run.label},
         {"levels", run.levels},
         {"expected_order", run.expected_order},
         {"failure", run.failure.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.failure)}});
  }
  for (const PairSeries& pair : pairs) {
    if (pair.metrics.empty()) continue;
    const std::size_t k = pair.metrics.size() - 1;
    nlohmann::json entry = {{"a", pair.a}, {"b", pair.b}, {"frame", pair.frames[k]}};
    entry["figures"] = nlohmann::json::object();
    for (const FigureVerdict& v : pair_verdicts(pair, find_run(refinement, pair.a),
                                                find_run(refinement, pair.b), columns, k)) {
      entry["figures"][v.column->name] = {{"gap", number_or_null(v.verdict.gap)},
                                          {"unit", v.column->unit().si},
                                          {"verdict", verdict_name(v.verdict.verdict)},
                                          {"why", v.verdict.why},
                                          {"error_a", bar_json(v.a)},
                                          {"error_b", bar_json(v.b)}};
    }
    std::vector<FigureVerdict> last =
        pair_verdicts(pair, find_run(refinement, pair.a), find_run(refinement, pair.b), columns, k);
    entry["conclusion"] = pair_conclusion(last);
    entry["phases"] = nlohmann::json::array();
    for (const PhaseVerdicts& phase : phase_verdicts(pair, find_run(refinement, pair.a),
                                                     find_run(refinement, pair.b), columns)) {
      nlohmann::json p = {{"phase", phase.phase},
                          {"start_time", phase.start_time},
                          {"end_time", phase.end_time},
                          {"end_frame", pair.frames[phase.last]}};
      for (const FigureVerdict& v : phase.verdicts) {
        p["figures"][v.column->name] = {{"gap", number_or_null(v.verdict.gap)},
                                        {"verdict", verdict_name(v.verdict.verdict)},
                                        {"e_a", number_or_null(v.a.estimate)},
                                        {"e_b", number_or_null(v.b.estimate)}};
      }
      p["conclusion"] = pair_conclusion(phase.verdicts);
      entry["phases"].push_back(p);
    }
    j["pairs"].push_back(entry);
  }
  return j;
}

std::string verdict_table(const std::vector<RunRefinement>& refinement,
                          const std::vector<PairSeries>& pairs) {
  if (refinement.empty()) return {};
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  std::string text;
  for (const PairSeries& pair : pairs) {
    if (pair.metrics.empty()) continue;
    const std::size_t k = pair.metrics.size() - 1;
    text += format_text("verdict, %s vs %s at t = %.3f s (error bars e from step refinement):\n",
                        pair.a.c_str(), pair.b.c_str(), pair.times[k]);
    text += format_text("  %-26s %10s  %-24s %-24s %s\n", "figure", "gap", "e a", "e b", "verdict");
    for (const FigureVerdict& v : pair_verdicts(pair, find_run(refinement, pair.a),
                                                find_run(refinement, pair.b), columns, k)) {
      if (!headline_verdict_figure(*v.column)) continue;
      const std::string name = v.column->name + " " + std::string(v.column->unit().shown);
      text += format_text("  %-26s %10s  %-24s %-24s %s\n", name.c_str(),
                          shown(*v.column, v.verdict.gap).c_str(), bar_text(*v.column, v.a).c_str(),
                          bar_text(*v.column, v.b).c_str(),
                          std::string(verdict_name(v.verdict.verdict)).c_str());
    }
    const RunRefinement* a = find_run(refinement, pair.a);
    const RunRefinement* b = find_run(refinement, pair.b);
    text += "  => " + pair_conclusion(pair_verdicts(pair, a, b, columns, k)) + "\n";
    std::string phases;
    for (const PhaseVerdicts& phase : phase_verdicts(pair, a, b, columns)) {
      for (const FigureVerdict& v : phase.verdicts) {
        if (v.column->name != "rms") continue;
        phases += format_text("%s%s %.2f-%.2f s: rms %s mm %s", phases.empty() ? "" : "; ",
                              phase.phase.c_str(), phase.start_time, phase.end_time,
                              shown(*v.column, v.verdict.gap).c_str(),
                              std::string(verdict_name(v.verdict.verdict)).c_str());
      }
    }
    if (!phases.empty()) text += "  phases of " + pair.a + ": " + phases + "\n";
  }
  for (const RunRefinement& run : refinement) {
    if (!run.failure.empty()) text += "  refinement of " + run.label + ": " + run.failure + "\n";
  }
  text +=
      "  rule: a gap differs when it exceeds e a + e b; \"--\": not in the asymptotic range "
      "(observed order p far from expected), no error bar (report.html says why)\n";
  return text;
}

std::string verdict_html(const std::vector<RunRefinement>& refinement,
                         const std::vector<PairSeries>& pairs) {
  if (refinement.empty()) return {};
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  std::string html = "<section id=\"verdict\"><h2>Verdict</h2>\n<p>" + html_escape(kRule) +
                     "</p>\n<table class=\"data\">\n<tr><th>run</th><th>expected order</th>"
                     "<th>refinements</th><th>failure</th></tr>\n";
  for (const RunRefinement& run : refinement) {
    html += "<tr><td>" + html_escape(run.label) + "</td><td>" + std::to_string(run.expected_order) +
            "</td><td>" + html_escape(join(run.levels)) + "</td><td>" + html_escape(run.failure) +
            "</td></tr>\n";
  }
  html += "</table>\n";
  for (const PairSeries& pair : pairs) {
    if (pair.metrics.empty()) continue;
    const std::size_t k = pair.metrics.size() - 1;
    html += "<h3>" + html_escape(pair.a) + " vs " + html_escape(pair.b) +
            format_text(" at t = %.3f s", pair.times[k]) +
            "</h3>\n<table class=\"data\">\n<tr><th>figure</th><th>gap</th><th>e " +
            html_escape(pair.a) + "</th><th>e " + html_escape(pair.b) +
            "</th><th>verdict</th><th>why</th></tr>\n";
    for (const FigureVerdict& v : pair_verdicts(pair, find_run(refinement, pair.a),
                                                find_run(refinement, pair.b), columns, k)) {
      html += "<tr><td>" + html_escape(v.column->label()) + " (" +
              html_escape(v.column->unit().shown) + ")</td><td>" + shown(*v.column, v.verdict.gap) +
              "</td><td>" + html_escape(bar_text(*v.column, v.a)) + "</td><td>" +
              html_escape(bar_text(*v.column, v.b)) + "</td><td>" +
              html_escape(verdict_name(v.verdict.verdict)) + "</td><td>" +
              html_escape(v.verdict.why) + "</td></tr>\n";
    }
    html += "</table>\n";
    const RunRefinement* a = find_run(refinement, pair.a);
    const RunRefinement* b = find_run(refinement, pair.b);
    html += "<p><b>" + html_escape(pair_conclusion(pair_verdicts(pair, a, b, columns, k))) +
            "</b></p>\n";
    const std::vector<PhaseVerdicts> phases = phase_verdicts(pair, a, b, columns);
    if (phases.empty()) continue;
    html += "<p>Per phase of " + html_escape(pair.a) +
            " (from its kinetic energy and contact), at each phase's last frame: gap, and the "
            "verdict.</p>\n<table class=\"data\">\n<tr><th>figure</th>";
    for (const PhaseVerdicts& phase : phases) {
      html += "<th>" + html_escape(phase.phase) +
              format_text(" %.2f-%.2f s", phase.start_time, phase.end_time) + "</th>";
    }
    html += "</tr>\n";
    for (std::size_t f = 0; f < phases.front().verdicts.size(); ++f) {
      const MetricsColumn& column = *phases.front().verdicts[f].column;
      if (!headline_verdict_figure(column)) continue;
      html += "<tr><td>" + html_escape(column.name) + " (" + html_escape(column.unit().shown) +
              ")</td>";
      for (const PhaseVerdicts& phase : phases) {
        const FigureVerdict& v = phase.verdicts[f];
        html += "<td>" + shown(column, v.verdict.gap) + " " +
                html_escape(verdict_name(v.verdict.verdict)) + "</td>";
      }
      html += "</tr>\n";
    }
    html += "</table>\n";
  }
  return html + "</section>\n";
}

}  // namespace clothcmp
