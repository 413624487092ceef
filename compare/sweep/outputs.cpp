#include "compare/sweep/outputs.h"

#include <cmath>
#include <string_view>
#include <utility>
#include <vector>

#include "compare/draw/html.h"
#include "compare/draw/work_precision_plot.h"
#include "compare/verdict/matched.h"
#include "compare/verdict/observed_order.h"
#include "core/run_files.h"
#include "core/text.h"

namespace clothcmp {
namespace {

// A number, or null where it is not finite (no figure).
nlohmann::json json_number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json figures_json(const ErrorFigures& f) {
  nlohmann::json out = nlohmann::json::object();
  for (ErrorMeasure m : kAllMeasures) out[measure_name(m)] = json_number(f.value(m));
  return out;
}

// A value of `measure` in its unit, without the unit (tables).
std::string shown(ErrorMeasure measure, double value) {
  return std::isfinite(value) ? format_text("%.4g", value * measure_scale(measure)) : "-";
}

// A table heading: "rms_mean (mm)", "drape_last (%)".
std::string heading(ErrorMeasure measure, const char* suffix = "") {
  return std::string(measure_name(measure)) + suffix + " (" + measure_unit(measure) + ")";
}

// The discrepancy columns of the printed table, the measures of the whole run (the HTML
// page shows every measure).
std::vector<ErrorMeasure> discrepancy_columns() {
  std::vector<ErrorMeasure> columns;
  for (const MeasureDefinition& m : kMeasures) {
    if (m.at != MeasuredAt::end_of_phase) columns.push_back(m.measure);
  }
  return columns;
}

std::string shown_order(double order) {
  return std::isfinite(order) ? format_text("%.2f", order) : "-";
}

const char* kOrderMethod =
    "least-squares slope of ln(error) against ln(dt) over the ladder's rungs with a finite "
    "positive error; rung-to-rung orders ln(e_i/e_i+1)/ln(n_i+1/n_i) give its range";

std::string order_rule_text() {
  std::vector<std::string_view> fallback;
  for (ErrorMeasure m : kFallbackMeasures) fallback.push_back(measure_name(m));
  return format_text(
      "A family enters the verdict on a measure only when (1) its reference converged on it "
      "(halving the reference's step moves it by at most %g x the family's smallest error) and "
      "(2) the measure converges along its ladder: the observed order p (%s) is within %g of "
      "the integrator's expected order, or, over at least %d rungs, p >= %g and the error falls "
      "at every rung (positive and consistent). Families that fail either are left out, and "
      "the verdict line says which and why. Without --measure, when the default measure does "
      "not qualify both a mycloth and a Bullet family, the verdict takes the first "
      "fold-insensitive measure (%s) that does, or, when the default qualifies no mycloth "
      "family, the first that qualifies one; it says so. A threshold given with --error keeps "
      "the measures of its unit.",
      kConvergedFraction, kOrderMethod, kOrderTolerance, kConsistentRungs, kPositiveOrder,
      join(fallback).c_str());
}

// "fall to 0.389 s, impact to 1.033 s, ...": where each phase of a reference run ends.
std::string phase_text(const RunPhases& ph, double fps) {
  const std::pair<const char*, FrameRange> named[] = {
      {"fall", ph.fall}, {"impact", ph.impact}, {"settling", ph.settling}, {"rest", ph.rest}};
  std::string text;
  for (const auto& [name, range] : named) {
    if (!text.empty()) text += ", ";
    text += range.empty() ? std::string(name) + " none"
                          : format_text("%s to %.3f s", name, (range.end - 1) / fps);
  }
  return text;
}

// The work-precision plot on the verdict's measure: one curve per family.
WorkPrecisionPlot plot_of(const SweepResult& result) {
  const ErrorMeasure measure = result.verdict.measure;
  WorkPrecisionPlot plot;
  plot.title = "Work-precision on " + result.scene_name + ": " + measure_description(measure) +
               " to the own converged run";
  plot.x_label = "cost: wall seconds per simulated second (one thread)";
  plot.y_label = std::string("error (") + measure_unit(measure) + ")";
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    WorkPrecisionCurve curve;
    curve.name = result.families[f].name;
    curve.dashed = result.families[f].bullet;
    for (const SweepPoint& p : result.points) {
      if (p.family != static_cast<int>(f)) continue;
      curve.points.push_back({p.cost, p.errors.value(measure), p.failed, p.pareto,
                              p.label + format_text(": %.3g s/s, ", p.cost) +
                                  with_unit(measure, p.errors.value(measure))});
    }
    plot.curves.push_back(std::move(curve));
  }
  return plot;
}

// sweep.json's sections, one per key.

nlohmann::json families_json(const SweepResult& result) {
  nlohmann::json families = nlohmann::json::array();
  for (const SweepFamily& f : result.families) {
    families.push_back({{"name", f.name},
                        {"solver", f.base.solver},
                        {"spec", to_text(f.base)},
                        {"steps_option", f.steps_option},
                        {"ladder", f.ladder},
                        {"reference_steps", f.reference_steps},
                        {"check_steps", f.check_steps},
                        {"expected_order", f.expected_order},
                        {"bullet", f.bullet}});
  }
  return families;
}

nlohmann::json points_json(const SweepResult& result) {
  nlohmann::json points = nlohmann::json::array();
  for (const SweepPoint& p : result.points) {
    points.push_back({{"family", result.families[p.family].name},
                      {"label", p.label},
                      {"steps_per_frame", p.steps},
                      {"status", p.failed ? "failed" : "ok"},
                      {"failure", p.failure},
                      {"error", figures_json(p.errors)},
                      {"observed_order", figures_json(p.order)},
                      {"repeats", p.repeats},
                      {"cost_seconds_per_simulated_second", json_number(p.cost)},
                      {"microseconds_per_step", json_number(p.us_per_step)},
                      {"nanoseconds_per_vertex_step", json_number(p.ns_per_vertex_step)},
                      {"pareto", p.pareto}});
  }
  return points;
}

nlohmann::json references_json(const SweepResult& result) {
  const auto range_json = [&](const FrameRange& r) {
    if (r.empty()) return nlohmann::json(nullptr);
    return nlohmann::json{{"first_frame", r.begin},
                          {"last_frame", r.end - 1},
                          {"end_time", (r.end - 1) / result.frames_per_second}};
  };
  nlohmann::json references = nlohmann::json::array();
  for (const SweepReference& r : result.references) {
    nlohmann::json converged;
    for (ErrorMeasure m : kAllMeasures) converged[measure_name(m)] = r.converged(m);
    references.push_back({{"family", result.families[r.family].name},
                          {"label", r.label},
                          {"twin", r.twin >= 0 ? nlohmann::json(result.families[r.twin].name)
                                               : nlohmann::json(nullptr)},
                          {"steps_per_frame", r.steps},
                          {"status", r.failed ? "failed" : "ok"},
                          {"failure", r.failure},
                          {"check_steps_per_frame", r.check_steps},
                          {"change_from_check", figures_json(r.change)},
                          {"smallest_error_of_ladder", figures_json(r.smallest)},
                          {"converged", converged},
                          {"phases",
                           {{"fall", range_json(r.phases.fall)},
                            {"impact", range_json(r.phases.impact)},
                            {"settling", range_json(r.phases.settling)},
                            {"rest", range_json(r.phases.rest)}}},
                          {"cost_seconds_per_simulated_second", json_number(r.cost)}});
  }
  return references;
}

nlohmann::json orders_json(const SweepResult& result) {
  nlohmann::json orders = nlohmann::json::array();
  for (const FamilyOrders& fo : result.orders) {
    nlohmann::json measures = nlohmann::json::object();
    for (ErrorMeasure m : kAllMeasures) {
      const MeasureOrder& o = fo.of(m);
      measures[measure_name(m)] = {{"order", json_number(o.order)},
                                   {"lowest_rung_order", json_number(o.lowest)},
                                   {"highest_rung_order", json_number(o.highest)},
                                   {"rungs", o.rungs},
                                   {"converges", o.converges},
                                   {"why", o.why}};
    }
    orders.push_back({{"family", result.families[fo.family].name},
                      {"expected_order", fo.expected_order},
                      {"measures", measures}});
  }
  return orders;
}

nlohmann::json discrepancies_json(const SweepResult& result) {
  nlohmann::json discrepancies = nlohmann::json::array();
  for (const SweepDiscrepancy& d : result.discrepancies) {
    discrepancies.push_back({{"a", result.families[d.a].name},
                             {"b", result.families[d.b].name},
                             {"figures", figures_json(d.figures)}});
  }
  return discrepancies;
}

nlohmann::json same_model_json(const SweepResult& result) {
  nlohmann::json same = nlohmann::json::array();
  for (const SameModel& s : result.same) {
    nlohmann::json ratios = nlohmann::json::array();
    for (std::size_t i = 0; i < s.steps.size(); ++i) {
      ratios.push_back({{"steps_per_frame", s.steps[i]},
                        {"bullet_cost_over_mycloth_cost", json_number(s.ratio[i])},
                        {"rms_mean_difference", json_number(s.error_gap[i])}});
    }
    same.push_back({{"mycloth", result.families[s.mycloth].name},
                    {"bullet", result.families[s.bullet].name},
                    {"reference_discrepancy_rms_mean", json_number(s.discrepancy)},
                    {"fraction_of_smaller_error", json_number(s.fraction)},
                    {"rule_fraction", kSameModelFraction},
                    {"rungs", ratios},
                    {"text", same_model_text(result, s)}});
  }
  return same;
}

nlohmann::json verdict_json(const SweepResult& result) {
  const SweepVerdict& verdict = result.verdict;
  nlohmann::json used = nlohmann::json::array();
  for (int f : verdict.families_used) used.push_back(result.families[f].name);
  const auto label_or_null = [&](int point) {
    return point >= 0 ? nlohmann::json(result.points[point].label) : nlohmann::json(nullptr);
  };
  return {{"text", verdict.text},
          {"measure", measure_name(verdict.measure)},
          {"measure_automatic", verdict.measure_automatic},
          {"threshold", json_number(verdict.threshold)},
          {"threshold_shown", json_number(verdict.threshold * measure_scale(verdict.measure))},
          {"unit_shown", measure_unit(verdict.measure)},
          {"threshold_given", verdict.threshold_given},
          {"families_used", used},
          {"left_out", verdict.left_out},
          {"fastest", label_or_null(verdict.fastest)},
          {"fastest_other", label_or_null(verdict.fastest_other)},
          {"ratio", json_number(verdict.ratio)},
          {"notes", verdict.notes}};
}

// sweep.html's sections, in page order. The page up to its tables: verdict, notes, the
// rules and the plot.
std::string html_intro(const SweepResult& result) {
  const ErrorMeasure vm = result.verdict.measure;
  std::string html = "<h1>Speed against error on " + html_escape(result.scene_name) + "</h1>\n";
  html += "<p><b>" + html_escape(result.verdict.text) + "</b></p>\n";
  for (const std::string& note : result.verdict.notes)
    html += "<p>Note: " + html_escape(note) + "</p>\n";
  for (const SameModel& same : result.same)
    html += "<p><b>Same model:</b> " + html_escape(same_model_text(result, same)) + "</p>\n";
  html += "<p>Verdict rule: " + html_escape(order_rule_text()) + "</p>\n";
  html +=
      "<p>Error: distance of each run to its own family's converged reference (the same run "
      "at " +
      std::to_string(result.settings.reference_factor) +
      "x its finest ladder step count per frame). Measures: rms_mean (RMS vertex distance "
      "averaged over frames), rms_last (at the last frame), chamfer_last (Chamfer distance at "
      "the last frame, fold-insensitive), centre_height (|centre-of-mass height difference| "
      "averaged over frames, fold-insensitive), drape_last (|drape coefficient difference| at "
      "the last frame, in percentage points, fold-insensitive), rms_fall, rms_impact, "
      "rms_settling, rms_rest "
      "(RMS vertex distance at the last frame of each phase of the reference run, from its "
      "kinetic energy and contact; - where the phase does not exist). The plot and the front "
      "use the verdict's measure, " +
      std::string(measure_name(vm)) + ". Cost: wall seconds per simulated second, one thread, " +
      (result.collected ? std::string("from each run's summary (one run each)")
                        : "median of " + std::to_string(result.settings.repeats) + " runs") +
      ". The Pareto front is ringed; failed runs are red crosses along the top edge. " +
      "Stability: a run is failed when it breaks a stability rule of docs/stability.md "
      "(non-finite, energy, strain, escape, penetration) or its solver stops." +
      "</p>\n";
  html += work_precision_svg(plot_of(result));
  return html;
}

std::string configurations_html(const SweepResult& result) {
  const ErrorMeasure vm = result.verdict.measure;
  std::string html =
      "<h2>Configurations</h2>\n<table><tr><th>configuration</th><th>steps/frame</th>";
  for (ErrorMeasure m : kAllMeasures) html += "<th>" + heading(m) + "</th>";
  html += std::string("<th>order (") + measure_name(vm) +
          ", from the previous rung)</th><th>s per sim s</th><th>ns/vertex/step</th>"
          "<th>status</th></tr>\n";
  for (const SweepPoint& p : result.points) {
    html += std::string("<tr") + (p.pareto ? " class=\"front\"" : "") + "><td class=\"l\">" +
            html_escape(p.label) + "</td><td>" + std::to_string(p.steps) + "</td>";
    for (ErrorMeasure m : kAllMeasures) html += "<td>" + shown(m, p.errors.value(m)) + "</td>";
    html += "<td>" + shown_order(p.order.value(vm)) + "</td><td>" + format_text("%.4g", p.cost) +
            "</td><td>" + format_text("%.4g", p.ns_per_vertex_step) + "</td><td class=\"l" +
            (p.failed ? " failed" : "") + "\">" +
            (p.failed   ? "failed: " + html_escape(p.failure)
             : p.pareto ? "Pareto front"
                        : "ok") +
            "</td></tr>\n";
  }
  return html + "</table>\n";
}

std::string orders_html(const SweepResult& result) {
  std::string html =
      "<h2>Observed order of convergence</h2>\n<p>Per family and measure: " +
      html_escape(kOrderMethod) +
      ". Shaded: the measure converges along the ladder by the rule above (hover for "
      "why).</p>\n<table><tr><th>family</th><th>expected order</th>";
  for (ErrorMeasure m : kAllMeasures) html += std::string("<th>") + measure_name(m) + "</th>";
  html += "</tr>\n";
  for (const FamilyOrders& fo : result.orders) {
    html += "<tr><td class=\"l\">" + html_escape(result.families[fo.family].name) + "</td><td>" +
            std::to_string(fo.expected_order) + "</td>";
    for (ErrorMeasure m : kAllMeasures) {
      const MeasureOrder& o = fo.of(m);
      html += std::string("<td") + (o.converges ? " class=\"conv\"" : "") + " title=\"" +
              html_escape(o.why) + "\">" + shown_order(o.order) +
              (std::isfinite(o.lowest) && o.rungs > 2
                   ? " (" + shown_order(o.lowest) + " to " + shown_order(o.highest) + ")"
                   : "") +
              "</td>";
    }
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

std::string references_html(const SweepResult& result) {
  const ErrorMeasure vm = result.verdict.measure;
  std::string html =
      "<h2>References</h2>\n<p>Each reference against the same run at twice its "
      "step (the check run): for a first-order method this is about the reference's own "
      "error. Converged: the change is at most " +
      format_text("%g", kConvergedFraction) +
      " x the family's smallest error shown. Phases: of the reference run, from its kinetic "
      "energy and contact.</p>\n<table><tr><th>reference</th><th>steps/frame</th><th>check "
      "steps</th>";
  for (ErrorMeasure m : kAllMeasures) html += "<th>" + heading(m, " change") + "</th>";
  html += std::string("<th>converged (") + measure_name(vm) + ")</th><th>phases</th></tr>\n";
  for (const SweepReference& r : result.references) {
    html += "<tr><td class=\"l\">" + html_escape(r.label) + "</td><td>" + std::to_string(r.steps) +
            "</td><td>" + std::to_string(r.check_steps) + "</td>";
    for (ErrorMeasure m : kAllMeasures) html += "<td>" + shown(m, r.change.value(m)) + "</td>";
    html += std::string("<td class=\"l\">") +
            (r.failed          ? "failed: " + html_escape(r.failure)
             : r.converged(vm) ? "yes"
                               : "no") +
            "</td><td class=\"l\">" +
            (r.failed ? "" : html_escape(phase_text(r.phases, result.frames_per_second))) +
            "</td></tr>\n";
  }
  return html + "</table>\n";
}

std::string discrepancies_html(const SweepResult& result) {
  std::string html =
      "<h2>Model discrepancy</h2>\n<p>Distance between the families' converged "
      "references: the model difference, a floor under the cross-solver difference at any "
      "step.</p>\n<table><tr><th>a</th><th>b</th>";
  for (ErrorMeasure m : kAllMeasures) html += "<th>" + heading(m) + "</th>";
  html += "</tr>\n";
  for (const SweepDiscrepancy& d : result.discrepancies) {
    html += "<tr><td class=\"l\">" + html_escape(result.families[d.a].name) +
            "</td><td class=\"l\">" + html_escape(result.families[d.b].name) + "</td>";
    for (ErrorMeasure m : kAllMeasures) html += "<td>" + shown(m, d.figures.value(m)) + "</td>";
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

}  // namespace

std::string sweep_csv(const SweepResult& result) {
  std::vector<std::string> header = {"family",          "solver", "label",  "spec",
                                     "steps_per_frame", "dt",     "status", "failure"};
  for (ErrorMeasure m : kAllMeasures) header.push_back(measure_name(m));
  for (ErrorMeasure m : kAllMeasures) header.push_back(std::string("order_") + measure_name(m));
  for (const char* name : {"repeats", "cost", "us_per_step", "ns_per_vertex_step", "pareto"})
    header.push_back(name);
  std::string csv = csv_row(header);
  for (const SweepPoint& p : result.points) {
    const SweepFamily& family = result.families[p.family];
    RunSpec spec = family.base;
    spec.options.emplace_back(family.steps_option, p.steps);
    spec.label = p.label;
    std::vector<std::string> row = {family.name,
                                    family.base.solver,
                                    p.label,
                                    to_text(spec),
                                    std::to_string(p.steps),
                                    format_double(1.0 / (result.frames_per_second * p.steps)),
                                    p.failed ? "failed" : "ok",
                                    p.failure};
    for (ErrorMeasure m : kAllMeasures) row.push_back(csv_number(p.errors.value(m)));
    for (ErrorMeasure m : kAllMeasures) row.push_back(csv_number(p.order.value(m)));
    for (const std::string& v :
         {std::to_string(p.repeats), csv_number(p.cost), csv_number(p.us_per_step),
          csv_number(p.ns_per_vertex_step), std::string(p.pareto ? "1" : "0")})
      row.push_back(v);
    csv += csv_row(row);
  }
  return csv;
}

nlohmann::json sweep_json(const SweepResult& result) {
  return {{"scene", result.scene_name},
          {"collected", result.collected},
          {"vertices", result.vertices},
          {"frames_per_second", result.frames_per_second},
          {"measure", measure_name(result.settings.measure)},
          {"measure_given", result.settings.measure_given},
          {"reference_factor", result.settings.reference_factor},
          {"repeats", result.settings.repeats},
          {"converged_fraction", kConvergedFraction},
          {"order_method", kOrderMethod},
          {"verdict_rule", order_rule_text()},
          {"stability_rule",
           "failed when a run breaks a stability rule of docs/stability.md (non-finite, energy, "
           "strain, escape, penetration; the scene's stability section) or its solver stops"},
          {"families", families_json(result)},
          {"points", points_json(result)},
          {"references", references_json(result)},
          {"observed_orders", orders_json(result)},
          {"discrepancies", discrepancies_json(result)},
          {"same_model", same_model_json(result)},
          {"twins", twins_json(result)},
          {"verdict", verdict_json(result)}};
}

std::string sweep_table(const SweepResult& result) {
  const ErrorMeasure vm = result.verdict.measure;
  std::string text = format_text("%-36s %5s", "configuration", "steps");
  for (ErrorMeasure m : kAllMeasures) text += format_text(" %9.9s", measure_name(m));
  text += format_text(" %6s %9s\n", "order", "s/sim s");
  for (const SweepPoint& p : result.points) {
    text += format_text("%-36s %5d", p.label.c_str(), p.steps);
    for (ErrorMeasure m : kAllMeasures)
      text += format_text(" %9s", shown(m, p.errors.value(m)).c_str());
    text += format_text(" %6s %9.4g %s%s\n", shown_order(p.order.value(vm)).c_str(), p.cost,
                        p.pareto ? "front" : "", p.failed ? ("FAILED: " + p.failure).c_str() : "");
  }
  text += std::string(
              "errors in mm (drape_last in percentage points) against each family's own "
              "reference; order: from the "
              "previous rung, on the ") +
          measure_name(vm) + "\n";
  text += std::string("observed order per family (") + kOrderMethod +
          "; * converges along the ladder):\n";
  text += format_text("  %-34s %3s", "family", "exp");
  for (ErrorMeasure m : kAllMeasures) text += format_text(" %9.9s", measure_name(m));
  text += "\n";
  for (const FamilyOrders& fo : result.orders) {
    text += format_text("  %-34s %3d", result.families[fo.family].name.c_str(), fo.expected_order);
    for (ErrorMeasure m : kAllMeasures) {
      const MeasureOrder& o = fo.of(m);
      text += format_text(" %9s", (shown_order(o.order) + (o.converges ? "*" : " ")).c_str());
    }
    text += "\n";
  }
  text += "references (change when the step is doubled) and the phases of their runs:\n";
  for (const SweepReference& r : result.references) {
    // A Bullet family's reference from its twin: named for the family that takes it.
    const std::string name =
        r.twin < 0 ? r.label : result.families[r.family].name + " <- " + r.label;
    text += format_text("  %-34s %5d", name.c_str(), r.steps);
    for (ErrorMeasure m : kAllMeasures)
      text += format_text(" %9s", shown(m, r.change.value(m)).c_str());
    text += format_text(" %s\n", r.failed          ? ("FAILED: " + r.failure).c_str()
                                 : r.converged(vm) ? "converged"
                                                   : "NOT converged");
    if (!r.failed) text += "    phases: " + phase_text(r.phases, result.frames_per_second) + "\n";
  }
  text += "model discrepancy between references (a floor under any cross-solver gap):\n";
  text += format_text("  %-30s %-30s", "a", "b");
  const std::vector<ErrorMeasure> columns = discrepancy_columns();
  for (ErrorMeasure m : columns) text += format_text(" %10s", heading(m).c_str());
  text += "\n";
  for (const SweepDiscrepancy& d : result.discrepancies) {
    text += format_text("  %-30s %-30s", result.families[d.a].name.c_str(),
                        result.families[d.b].name.c_str());
    for (ErrorMeasure m : columns)
      text += format_text(" %10s", shown(m, d.figures.value(m)).c_str());
    text += "\n";
  }
  for (const SweepTwin& twin : result.twins) text += "twin: " + twin_summary(result, twin) + "\n";
  for (const std::string& note : result.verdict.notes) text += "note: " + note + "\n";
  for (const SameModel& same : result.same)
    text += "same model: " + same_model_text(result, same) + "\n";
  text += result.verdict.text + "\n";
  return text;
}

// The sweep page's own style: its tables are right-aligned numbers.
constexpr const char* kSweepStyle =
    "<style>body{font-family:sans-serif;margin:2em;max-width:1200px}"
    "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;"
    "text-align:right}th{background:#eee}td.l{text-align:left}.failed{color:#c00}"
    ".front{font-weight:bold}td.conv{background:#dfd}</style>";

std::string sweep_html(const SweepResult& result) {
  return html_page("clothcmp sweep: " + result.scene_name,
                   html_intro(result) + configurations_html(result) + orders_html(result) +
                       references_html(result) + discrepancies_html(result),
                   {.style = kSweepStyle});
}

render::Image sweep_image(const SweepResult& result) {
  return work_precision_image(plot_of(result));
}

}  // namespace clothcmp
