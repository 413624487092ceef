#include "compare/verdict/verdict_tables.h"

#include <cmath>

#include "compare/draw/html.h"
#include "core/text.h"

namespace clothcmp {

const char* const kVerdictRule =
    "each run again with its step halved and quartered (per-second damping and friction, "
    "resting plane contacts); "
    "d1 = the figure between the run and its step halved, d2 = between halved and quartered, "
    "observed order p = log2(d1/d2), error estimate e = Fs d1/(1 - 2^-p) (Richardson, with "
    "Roache's factor of safety Fs = 1.25, or 3 when p is assumed). A gap between two runs "
    "counts as a difference of their models when it exceeds e_a + e_b (the converged runs are "
    "then at least gap - e_a - e_b apart). Otherwise they agree within error when e_a + e_b "
    "is within the figure's tolerance, and the verdict is unresolved when the bars are wider "
    "(they could hide a difference that matters). When p is more than 0.5 from the "
    "integrator's order the runs are not in the asymptotic range (contact, the cap, folds): "
    "no error bar, verdict inconclusive. With one refinement p is assumed. A twin (a cheaper "
    "run of the same discrete model) refines in place of a run when it follows the run to "
    "within 1 % of its own self-difference.";

namespace {

// A value shown in the figure's unit, e.g. "12.3".
std::string shown(const MetricsColumn& column, double value) {
  return shown_number(column.unit(), value);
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
          {"estimate", number_or_null(bar.estimate)},
          {"twin", bar.twin.empty() ? nlohmann::json(nullptr) : nlohmann::json(bar.twin)},
          {"twin_gap", number_or_null(bar.twin_gap)},
          {"twin_refused", bar.twin_refused()}};
}

nlohmann::json figure_json(const FigureVerdict& v) {
  return {{"gap", number_or_null(v.verdict.gap)},
          {"unit", v.column->unit().si},
          {"verdict", verdict_name(v.verdict.verdict)},
          {"resolution", number_or_null(v.verdict.resolution)},
          {"tolerance", number_or_null(v.verdict.tolerance)},
          {"why", v.verdict.why},
          {"error_a", bar_json(v.a)},
          {"error_b", bar_json(v.b)}};
}

// The terminal shows the headline figures and every other figure that differs.
bool shown_in_terminal(const FigureVerdict& v) {
  return headline_verdict_figure(*v.column) || v.verdict.verdict == Verdict::differ;
}

// The terminal's line of phases: rms in each phase, and every figure that differs there.
std::string phases_line(const std::vector<PhaseVerdicts>& phases) {
  std::string text;
  for (const PhaseVerdicts& phase : phases) {
    std::string figures;
    for (const FigureVerdict& v : phase.verdicts) {
      if (v.column->name != "rms" && v.verdict.verdict != Verdict::differ) continue;
      figures += format_text("%s%s %s %s %s", figures.empty() ? "" : ", ", v.column->name.c_str(),
                             shown(*v.column, v.verdict.gap).c_str(),
                             std::string(v.column->unit().shown).c_str(),
                             verdict_text(v.verdict, v.column->unit()).c_str());
    }
    text += format_text("%s%s %.2f-%.2f s: ", text.empty() ? "" : "; ", phase.phase.c_str(),
                        phase.start_time, phase.end_time) +
            figures;
  }
  return text;
}

}  // namespace

const RunRefinement* VerdictSources::run(const std::string& label) const {
  for (const RunRefinement& r : refinement) {
    if (r.label == label) return &r;
  }
  return nullptr;
}

std::vector<FigureVerdict> VerdictSources::at(const PairSeries& pair,
                                              const std::vector<MetricsColumn>& columns,
                                              std::size_t k) const {
  return pair_verdicts(pair, run(pair.a), run(pair.b), columns, k, tolerances);
}

std::vector<PhaseVerdicts> VerdictSources::phases(const PairSeries& pair,
                                                  const std::vector<MetricsColumn>& columns) const {
  return phase_verdicts(pair, run(pair.a), run(pair.b), columns, tolerances);
}

std::string bar_text(const MetricsColumn& column, const ErrorBar& bar) {
  if (bar.twin_refused()) return "-- (twin off)";
  if (bar.levels == 0) return "--";
  const std::string twin = bar.twin.empty() ? "" : " twin";
  if (bar.order_assumed) {
    return shown(column, bar.estimate) + " (p=" + std::to_string(bar.expected_order) + " assumed)" +
           twin;
  }
  if (!bar.asymptotic) {
    return (std::isnan(bar.observed_order)
                ? std::string("-- (no order)")
                : format_text("-- (p %.2f, expected %d)", bar.observed_order, bar.expected_order)) +
           twin;
  }
  return shown(column, bar.estimate) + format_text(" (p %.2f)", bar.observed_order) + twin;
}

nlohmann::json refinement_json(const VerdictSources& sources,
                               const std::vector<PairSeries>& pairs) {
  nlohmann::json j = {{"rule", kVerdictRule}, {"order_tolerance", kOrderTolerance}};
  j["runs"] = nlohmann::json::array();
  j["pairs"] = nlohmann::json::array();
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  for (const RunRefinement& run : sources.refinement) {
    j["runs"].push_back(
        {{"label", run.label},
         {"levels", run.levels},
         {"expected_order", run.expected_order},
         {"twin", run.twin.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.twin)},
         {"plane_note",
          run.plane_note.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.plane_note)},
         {"failure", run.failure.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.failure)}});
  }
  for (const PairSeries& pair : pairs) {
    if (pair.metrics.empty()) continue;
    const std::size_t k = pair.metrics.size() - 1;
    nlohmann::json entry = {{"a", pair.a}, {"b", pair.b}, {"frame", pair.frames[k]}};
    entry["figures"] = nlohmann::json::object();
    const std::vector<FigureVerdict> last = sources.at(pair, columns, k);
    for (const FigureVerdict& v : last) entry["figures"][v.column->name] = figure_json(v);
    entry["conclusion"] = pair_conclusion(last);
    entry["phases"] = nlohmann::json::array();
    for (const PhaseVerdicts& phase : sources.phases(pair, columns)) {
      nlohmann::json p = {{"phase", phase.phase},
                          {"start_time", phase.start_time},
                          {"end_time", phase.end_time},
                          {"end_frame", pair.frames[phase.last]}};
      for (const FigureVerdict& v : phase.verdicts) {
        p["figures"][v.column->name] = {{"gap", number_or_null(v.verdict.gap)},
                                        {"verdict", verdict_name(v.verdict.verdict)},
                                        {"resolution", number_or_null(v.verdict.resolution)},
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

std::string verdict_table(const VerdictSources& sources, const std::vector<PairSeries>& pairs) {
  if (sources.refinement.empty()) return {};
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  std::string text;
  for (const PairSeries& pair : pairs) {
    if (pair.metrics.empty()) continue;
    const std::size_t k = pair.metrics.size() - 1;
    text += format_text("verdict, %s vs %s at t = %.3f s (error bars e from step refinement):\n",
                        pair.a.c_str(), pair.b.c_str(), pair.times[k]);
    text += format_text("  %-26s %10s  %-29s %-29s %s\n", "figure", "gap", "e a", "e b", "verdict");
    const std::vector<FigureVerdict> last = sources.at(pair, columns, k);
    for (const FigureVerdict& v : last) {
      if (!shown_in_terminal(v)) continue;
      const std::string name = v.column->name + " " + std::string(v.column->unit().shown);
      text += format_text("  %-26s %10s  %-29s %-29s %s\n", name.c_str(),
                          shown(*v.column, v.verdict.gap).c_str(), bar_text(*v.column, v.a).c_str(),
                          bar_text(*v.column, v.b).c_str(),
                          verdict_text(v.verdict, v.column->unit()).c_str());
    }
    text += "  => " + pair_conclusion(last) + "\n";
    const std::string phases = phases_line(sources.phases(pair, columns));
    if (!phases.empty()) text += "  phases of " + pair.a + ": " + phases + "\n";
  }
  for (const RunRefinement& run : sources.refinement) {
    if (!run.failure.empty()) text += "  refinement of " + run.label + ": " + run.failure + "\n";
    if (!run.plane_note.empty()) {
      text += "  refinement of " + run.label + ": " + run.plane_note + "\n";
    }
  }
  text +=
      "  rule: a gap differs when it exceeds e a + e b; within error when e a + e b is within "
      "the figure's tolerance, else unresolved; \"--\": not in the asymptotic range (observed "
      "order p far from expected), no error bar; twin: a cheaper run of the same model refined "
      "in its place (report.html says why)\n";
  return text;
}

std::string verdict_html(const VerdictSources& sources, const std::vector<PairSeries>& pairs) {
  if (sources.refinement.empty()) return {};
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  std::string html = "<section id=\"verdict\"><h2>Verdict</h2>\n<p>" + html_escape(kVerdictRule) +
                     "</p>\n<table class=\"data\">\n<tr><th>run</th><th>expected order</th>"
                     "<th>refinements</th><th>failure or note</th></tr>\n";
  for (const RunRefinement& run : sources.refinement) {
    const std::string levels =
        run.twin.empty() ? join(run.levels) : "its twin " + run.twin + ": " + join(run.levels);
    html += "<tr><td>" + html_escape(run.label) + "</td><td>" + std::to_string(run.expected_order) +
            "</td><td>" + html_escape(levels) + "</td><td>" +
            html_escape(run.failure + (run.failure.empty() || run.plane_note.empty() ? "" : "; ") +
                        run.plane_note) +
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
    const std::vector<FigureVerdict> last = sources.at(pair, columns, k);
    for (const FigureVerdict& v : last) {
      html += "<tr><td>" + html_escape(v.column->label()) + " (" +
              html_escape(v.column->unit().shown) + ")</td><td>" + shown(*v.column, v.verdict.gap) +
              "</td><td>" + html_escape(bar_text(*v.column, v.a)) + "</td><td>" +
              html_escape(bar_text(*v.column, v.b)) + "</td><td>" +
              html_escape(verdict_text(v.verdict, v.column->unit())) + "</td><td>" +
              html_escape(v.verdict.why) + "</td></tr>\n";
    }
    html += "</table>\n<p><b>" + html_escape(pair_conclusion(last)) + "</b></p>\n";
    const std::vector<PhaseVerdicts> phases = sources.phases(pair, columns);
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
      bool differs = false;
      for (const PhaseVerdicts& phase : phases) {
        differs = differs || phase.verdicts[f].verdict.verdict == Verdict::differ;
      }
      if (!headline_verdict_figure(column) && !differs) continue;
      html += "<tr><td>" + html_escape(column.name) + " (" + html_escape(column.unit().shown) +
              ")</td>";
      for (const PhaseVerdicts& phase : phases) {
        const FigureVerdict& v = phase.verdicts[f];
        html += "<td>" + shown(column, v.verdict.gap) + " " +
                html_escape(verdict_text(v.verdict, column.unit())) + "</td>";
      }
      html += "</tr>\n";
    }
    html += "</table>\n";
  }
  return html + "</section>\n";
}

}  // namespace clothcmp
