#include "compare/verdict/matched.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "compare/draw/html.h"

namespace clothcmp {
namespace {

using nlohmann::json;

// The figures the decomposition shows: index-bound, surface and centre of mass.
constexpr std::string_view kFigures[] = {"rms", "chamfer", "centre_offset"};

const MetricsColumn* column_named(const std::vector<MetricsColumn>& columns,
                                  std::string_view name) {
  for (const MetricsColumn& column : columns) {
    if (column.of == Of::pair && column.name == name) return &column;
  }
  return nullptr;
}

double value_at(const PairSeries& pair, const MetricsColumn& column, std::int64_t frame) {
  for (std::size_t k = 0; k < pair.frames.size(); ++k) {
    if (pair.frames[k] == frame) {
      return column.value(pair_frame(pair, k));
    }
  }
  return std::nan("");  // the run stopped before this frame
}

std::string shown(const FigureUnit& unit, double value) {
  return std::isfinite(value) ? shown_number(unit, value) : std::string("--");
}

}  // namespace

double base_gap(const MatchedFigure& figure, std::size_t t, std::size_t i) {
  const std::vector<ModelTerm>& terms = cs184_terms();
  if (t < terms.size() && !terms[t].base.empty()) {
    for (std::size_t b = 0; b < t && b < figure.term_gap.size(); ++b) {
      if (terms[b].name == terms[t].base && i < figure.term_gap[b].size()) {
        return figure.term_gap[b][i];
      }
    }
  }
  return i < figure.matched_gap.size() ? figure.matched_gap[i] : std::nan("");
}

const std::vector<ModelTerm>& cs184_terms() {
  static const std::vector<ModelTerm> terms = {
      {"cap",
       "CS184's deformation cap (Provot's 10 % stretch limit)",
       {{"deformation_cap", true}},
       ""},
      {"per_step_damping",
       "CS184's per-step damping law (equal to per-second at the scene's step)",
       {{"damping_model", "per_step"}},
       ""},
      {"cs184_contact",
       "CS184's collision rule (projection to the surface, (1 - friction) of the tangential "
       "step) instead of Bullet's velocity contacts",
       {{"contact_rule", "cs184"}},
       ""},
      {"per_step_friction",
       "CS184's per-step friction law, with its collision rule (equal at the scene's step)",
       {{"contact_rule", "cs184"}, {"friction_model", "per_step"}},
       "cs184_contact"},
      {"verlet",
       "CS184's Verlet integrator instead of symplectic Euler, with its collision rule",
       {{"integrator", "verlet"}},
       "cs184_contact"},
  };
  return terms;
}

std::vector<RunSpec> matched_specs(int refine) {
  const auto matched = [](std::string label) {
    RunSpec spec;
    spec.solver = "mycloth";
    spec.label = std::move(label);
    spec.origin = "--matched";
    spec.options = {{"integrator", "symplectic_euler"}, {"deformation_cap", false},
                    {"self_collision", false},          {"damping_model", "per_second"},
                    {"friction_model", "per_second"},   {"contact_rule", "bullet_deformable"}};
    spec.refine = 0;
    return spec;
  };
  std::vector<RunSpec> specs = {matched("mycloth-matched")};
  specs.front().refine = refine;
  for (const ModelTerm& term : cs184_terms()) {
    RunSpec spec = matched("mycloth-matched+" + std::string(term.name));
    for (const auto& option : term.options) {
      std::erase_if(spec.options,
                    [&option](const auto& given) { return given.first == option.first; });
      spec.options.push_back(option);
    }
    // Bullet's rule acts on velocities, which only symplectic Euler here carries as Bullet
    // does: another integrator runs CS184's rule.
    const bool symplectic = std::any_of(
        spec.options.begin(), spec.options.end(),
        [](const auto& o) { return o.first == "integrator" && o.second == "symplectic_euler"; });
    if (!symplectic) {
      std::erase_if(spec.options, [](const auto& o) { return o.first == "contact_rule"; });
    }
    specs.push_back(std::move(spec));
  }
  return specs;
}

MatchedReport matched_report(const std::vector<PairSeries>& pairs,
                             const std::vector<RunRefinement>& refinement) {
  MatchedReport report;
  if (pairs.empty() || pairs.front().metrics.empty()) return report;
  const PairSeries& matched = pairs.front();
  report.bullet = matched.a;
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  const RunRefinement* bullet = nullptr;
  const RunRefinement* ours = nullptr;
  for (const RunRefinement& run : refinement) {
    if (run.label == matched.a) bullet = &run;
    if (run.label == matched.b) ours = &run;
  }
  // The end of the fall (before any contact: what the two models share apart from the
  // contact rule), 1 s (the cloth is on the sphere in the canonical scenes) and the last
  // frame the matched pair reached.
  double fall_end = -1.0;
  for (const PhaseVerdicts& phase : phase_verdicts(matched, bullet, ours, columns)) {
    if (phase.phase != "fall" || phase.last + 1 >= matched.frames.size()) continue;
    report.frames.push_back(matched.frames[phase.last]);
    report.times.push_back(matched.times[phase.last]);
    fall_end = matched.times[phase.last];
  }
  for (std::size_t k = 0; k < matched.times.size(); ++k) {
    if (matched.times[k] >= 1.0 - 1e-9 && matched.times[k] > fall_end &&
        k + 1 < matched.times.size()) {
      report.frames.push_back(matched.frames[k]);
      report.times.push_back(matched.times[k]);
      break;
    }
  }
  report.frames.push_back(matched.frames.back());
  report.times.push_back(matched.times.back());

  for (const std::string_view name : kFigures) {
    const MetricsColumn* column = column_named(columns, name);
    if (column == nullptr) continue;
    MatchedFigure& figure = report.figures.emplace_back();
    figure.name = column->name;
    figure.label = column->label();
    figure.unit = column->unit();
    for (const std::int64_t frame : report.frames) {
      figure.matched_gap.push_back(value_at(matched, *column, frame));
    }
    for (std::size_t t = 1; t < pairs.size(); ++t) {
      std::vector<double>& gaps = figure.term_gap.emplace_back();
      for (const std::int64_t frame : report.frames) {
        gaps.push_back(value_at(pairs[t], *column, frame));
      }
    }
  }

  const std::vector<FigureVerdict> last =
      pair_verdicts(matched, bullet, ours, columns, matched.metrics.size() - 1);
  for (const FigureVerdict& v : last) {
    if (v.column->of != Of::pair ||
        std::find(std::begin(kFigures), std::end(kFigures), v.column->name) == std::end(kFigures)) {
      continue;
    }
    report.verdicts.emplace_back(v.column->name, v.verdict);
  }
  report.summary =
      matched.b + " against " + matched.a + " at the last frame: " + pair_conclusion(last) + ".";
  if (fall_end >= 0.0 && !report.figures.empty() && report.figures.front().name == "rms") {
    const MatchedFigure& rms = report.figures.front();
    report.summary += format_text(
        " Before contact (the end of the fall, t = %.3f s) they are %s mm "
        "apart (RMS), %s mm at the last frame",
        fall_end, shown(rms.unit, rms.matched_gap.front()).c_str(),
        shown(rms.unit, rms.matched_gap.back()).c_str());
    // Against the step error: the runs' own self-differences at the last frame.
    for (const FigureVerdict& v : last) {
      if (v.column->name != "rms") continue;
      const double smaller = std::min(v.a.self_difference, v.b.self_difference);
      if (!(smaller > 0.0)) break;
      const double gap = rms.matched_gap.back();
      report.summary += format_text(
          "; halving the step moves %s by %s mm and %s by %s mm, %s", matched.a.c_str(),
          shown(rms.unit, v.a.self_difference).c_str(), matched.b.c_str(),
          shown(rms.unit, v.b.self_difference).c_str(),
          gap < kSameModelFraction * smaller
              ? format_text("so the matched run follows Bullet's own discrete motion (a gap %.2g "
                            "times the smaller, below %g)",
                            gap / smaller, kSameModelFraction)
                    .c_str()
              : format_text("%.2g times the gap", smaller / gap).c_str());
      break;
    }
    report.summary += ".";
  }
  return report;
}

json matched_json(const MatchedReport& report) {
  json j = {{"bullet", report.bullet},
            {"times", report.times},
            {"frames", report.frames},
            {"summary", report.summary}};
  j["terms"] = json::array();
  for (const ModelTerm& term : cs184_terms()) {
    j["terms"].push_back({{"name", term.name}, {"description", term.description}});
  }
  for (const MatchedFigure& figure : report.figures) {
    json f = {{"unit", figure.unit.si}};
    const auto numbers = [](const std::vector<double>& values) {
      json list = json::array();
      for (const double x : values) list.push_back(std::isfinite(x) ? json(x) : json(nullptr));
      return list;
    };
    f["matched_gap"] = numbers(figure.matched_gap);
    for (std::size_t t = 0; t < figure.term_gap.size() && t < cs184_terms().size(); ++t) {
      std::vector<double> contribution;
      for (std::size_t i = 0; i < figure.term_gap[t].size(); ++i) {
        contribution.push_back(figure.term_gap[t][i] - base_gap(figure, t, i));
      }
      f["terms"][std::string(cs184_terms()[t].name)] = {{"gap", numbers(figure.term_gap[t])},
                                                        {"contribution", numbers(contribution)}};
    }
    j["figures"][figure.name] = f;
  }
  for (const auto& [name, verdict] : report.verdicts) {
    j["verdicts"][name] = {{"verdict", verdict_name(verdict.verdict)}, {"why", verdict.why}};
  }
  return j;
}

std::string matched_table(const MatchedReport& report) {
  if (report.figures.empty()) return {};
  std::string text = "matched model: " + report.bullet +
                     " against mycloth-matched and one CS184 "
                     "term switched on at a time (gap; the term's contribution in brackets)\n";
  text += format_text("  %-38s", "run");
  for (const MatchedFigure& figure : report.figures) {
    for (const double t : report.times) {
      text += format_text(" %20s", format_text("%s %s @%.2gs", figure.name.c_str(),
                                               std::string(figure.unit.shown).c_str(), t)
                                       .c_str());
    }
  }
  text += "\n" + format_text("  %-38s", "mycloth-matched");
  for (const MatchedFigure& figure : report.figures) {
    for (const double gap : figure.matched_gap) {
      text += format_text(" %20s", shown(figure.unit, gap).c_str());
    }
  }
  text += "\n";
  for (std::size_t t = 0; t < cs184_terms().size(); ++t) {
    const ModelTerm& term = cs184_terms()[t];
    text +=
        format_text("  %-38s", ("+" + std::string(term.name) +
                                (term.base.empty() ? "" : " (on " + std::string(term.base) + ")"))
                                   .c_str());
    for (const MatchedFigure& figure : report.figures) {
      if (t >= figure.term_gap.size()) continue;
      for (std::size_t i = 0; i < figure.term_gap[t].size(); ++i) {
        const double gap = figure.term_gap[t][i];
        text += format_text(" %20s", (shown(figure.unit, gap) + " (" +
                                      shown(figure.unit, gap - base_gap(figure, t, i)) + ")")
                                         .c_str());
      }
    }
    text += "\n";
  }
  if (!report.summary.empty()) text += "  " + report.summary + "\n";
  return text;
}

std::string matched_html(const MatchedReport& report) {
  if (report.figures.empty()) return {};
  std::string html =
      "<section id=\"matched\"><h2>Matched model and decomposition</h2>\n<p>mycloth-matched runs "
      "the model of Bullet's deformable path: symplectic Euler with the same drag recurrence, "
      "the same springs, no deformation cap, no self-collision, per-second damping, and "
      "Bullet's node contacts (velocities corrected at the margin, a position-only push for a "
      "node inside, Coulomb friction that sticks inside the cone, the sphere's distance and "
      "normal from the same sparse signed distance field). Each further row switches one "
      "CS184 term back on; its contribution (in brackets) is its gap minus the gap of the run "
      "it adds to: the matched run, or for the per-step friction law and Verlet, which need "
      "CS184's collision rule, that rule's run.</p>\n";
  if (!report.summary.empty()) html += "<p><b>" + html_escape(report.summary) + "</b></p>\n";
  html += "<table class=\"data\">\n<tr><th>run</th>";
  for (const MatchedFigure& figure : report.figures) {
    for (const double t : report.times) {
      html += "<th>" + html_escape(figure.label) + " (" + html_escape(figure.unit.shown) + ") " +
              format_text("at %.3g s", t) + "</th>";
    }
  }
  html += "</tr>\n<tr><td>mycloth-matched</td>";
  for (const MatchedFigure& figure : report.figures) {
    for (const double gap : figure.matched_gap) html += "<td>" + shown(figure.unit, gap) + "</td>";
  }
  html += "</tr>\n";
  for (std::size_t t = 0; t < cs184_terms().size(); ++t) {
    html += "<tr><td>+ " + html_escape(cs184_terms()[t].description) + "</td>";
    for (const MatchedFigure& figure : report.figures) {
      if (t >= figure.term_gap.size()) continue;
      for (std::size_t i = 0; i < figure.term_gap[t].size(); ++i) {
        const double gap = figure.term_gap[t][i];
        html += "<td>" + shown(figure.unit, gap) + " (" +
                shown(figure.unit, gap - base_gap(figure, t, i)) + ")</td>";
      }
    }
    html += "</tr>\n";
  }
  return html + "</table>\n</section>\n";
}

}  // namespace clothcmp
