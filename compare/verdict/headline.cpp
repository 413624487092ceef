#include "compare/verdict/headline.h"

#include <algorithm>
#include <cmath>

#include "compare/draw/html.h"
#include "core/text.h"

namespace clothcmp {
namespace {

std::string value_text(const MetricsColumn& column, double value) {
  return shown_with_unit(column.unit(), value);
}

std::string bars_text(const FigureVerdict& v) {
  return "bars +-" + value_text(*v.column, v.verdict.resolution);
}

// "rms 12.3 mm (bars +-4 mm)"
std::string gap_item(const FigureVerdict& v) {
  return v.column->name + " " + value_text(*v.column, v.verdict.gap) + " (" + bars_text(v) + ")";
}

// "differ:" every figure beyond its bars at the last frame, then in each phase.
std::string differ_line(const std::vector<FigureVerdict>& last,
                        const std::vector<PhaseVerdicts>& phases) {
  std::vector<std::string> items;
  for (const FigureVerdict& v : last) {
    if (v.verdict.verdict == Verdict::differ) items.push_back(gap_item(v));
  }
  for (const PhaseVerdicts& phase : phases) {
    std::vector<std::string> in_phase;
    for (const FigureVerdict& v : phase.verdicts) {
      if (v.verdict.verdict == Verdict::differ) in_phase.push_back(gap_item(v));
    }
    if (!in_phase.empty()) items.push_back("in the " + phase.phase + ": " + join(in_phase));
  }
  return "differ: " +
         (items.empty() ? std::string("nothing beyond the error bars") : join(items, "; "));
}

// Why a figure has no verdict: the first run whose bar is missing or out of range.
std::string no_verdict_reason(const FigureVerdict& v, const std::string& a, const std::string& b) {
  for (const auto& [bar, label] : {std::pair{&v.a, &a}, std::pair{&v.b, &b}}) {
    if (bar->twin_refused()) return *label + "'s twin does not follow it here";
    if (bar->levels == 0) return *label + " was not refined";
    if (!bar->asymptotic) {
      return *label + " is not in the asymptotic range" +
             (std::isnan(bar->observed_order)
                  ? std::string(" (no order)")
                  : format_text(" (observed order %.2f on %s, expected %d)", bar->observed_order,
                                v.column->name.c_str(), bar->expected_order));
    }
  }
  return "the gap is not finite";
}

// "agree:", "unresolved:" and "no verdict:" over the headline figures at the last frame.
void open_lines(const std::vector<FigureVerdict>& last, const std::string& a, const std::string& b,
                std::vector<std::string>& lines) {
  std::vector<std::string> within, unresolved, open;
  std::string reason;
  for (const FigureVerdict& v : last) {
    if (!headline_verdict_figure(*v.column)) continue;
    switch (v.verdict.verdict) {
      case Verdict::differ:
        break;
      case Verdict::within_error:
        within.push_back(gap_item(v));
        break;
      case Verdict::unresolved:
        unresolved.push_back(v.column->name + " (" + bars_text(v) + ", tolerance " +
                             value_text(*v.column, v.verdict.tolerance) + ")");
        break;
      default:
        open.push_back(v.column->name);
        if (reason.empty()) reason = no_verdict_reason(v, a, b);
    }
  }
  if (!within.empty()) lines.push_back("agree within informative bars: " + join(within));
  if (!unresolved.empty()) lines.push_back("unresolved: " + join(unresolved));
  if (!open.empty()) lines.push_back("no verdict on " + join(open) + ": " + reason);
}

// Where each side's bars came from, and each side's own step error: how far halving its
// step moves its first headline figure.
std::string bars_line(const VerdictSources& sources, const PairSeries& pair,
                      const std::vector<FigureVerdict>& last) {
  const FigureVerdict* first = nullptr;
  for (const FigureVerdict& v : last) {
    if (first == nullptr && headline_verdict_figure(*v.column)) first = &v;
  }
  std::vector<std::string> items;
  for (const std::string& label : {pair.a, pair.b}) {
    const RunRefinement* run = sources.run(label);
    if (run == nullptr || run->levels.empty()) {
      items.push_back(label + " not refined");
      continue;
    }
    std::string item = label + ": ";
    if (!run->twin.empty()) {
      item += "from its twin " + run->twin + " (the same discrete model) refined " +
              std::to_string(run->levels.size()) + " times in its place";
    } else if (run->levels.size() == 1) {
      item += "assumed (one refinement, order " + std::to_string(run->expected_order) +
              " taken, factor of safety 3)";
    } else {
      item += "refined " + std::to_string(run->levels.size()) + " times";
    }
    const ErrorBar* bar = first == nullptr ? nullptr : label == pair.a ? &first->a : &first->b;
    if (bar != nullptr && std::isfinite(bar->self_difference)) {
      item += ", halving its step moves " + first->column->name + " by " +
              value_text(*first->column, std::abs(bar->self_difference));
    }
    if (!run->plane_note.empty()) item += " (on the plane its d1 mixes in a change of physics)";
    items.push_back(item);
  }
  return "bars: " + join(items, "; ");
}

// "model:" the matched model's decomposition of the gap, for the pair against its Bullet run.
std::string model_line(const MatchedReport& matched, const PairSeries& pair) {
  if (matched.figures.empty() || pair.b != matched.bullet) return {};
  const MatchedFigure& figure = matched.figures.front();  // rms
  const std::size_t last = figure.matched_gap.size() - 1;
  std::vector<std::pair<double, std::string>> terms;
  for (std::size_t t = 0; t < figure.term_gap.size() && t < cs184_terms().size(); ++t) {
    const double contribution = figure.term_gap[t][last] - base_gap(figure, t, last);
    terms.emplace_back(contribution, std::string(cs184_terms()[t].name));
  }
  std::stable_sort(terms.begin(), terms.end(), [](const auto& x, const auto& y) {
    return std::abs(x.first) > std::abs(y.first);
  });
  // A term that moves the gap by less than a micrometre (rounding) is listed apart.
  std::vector<std::string> items, none;
  for (const auto& [contribution, name] : terms) {
    if (std::abs(contribution) < 1e-6) {
      none.push_back(name);
    } else {
      items.push_back(name + format_text(" %+.3g", figure.unit.scale * contribution));
    }
  }
  if (!none.empty()) items.push_back("no effect: " + join(none));
  return format_text(
             "model: the terms of CS184's model Bullet lacks, each alone (%s %s at %.3g s): ",
             figure.name.c_str(), std::string(figure.unit.shown).c_str(), matched.times.back()) +
         join(items) +
         format_text("; the same model in our code (mycloth-matched) follows %s to %.3g %s",
                     matched.bullet.c_str(), figure.unit.scale * figure.matched_gap[last],
                     std::string(figure.unit.shown).c_str());
}

// "next:" the command that would resolve what is left open.
std::string next_line(const PairSeries& pair, const std::vector<FigureVerdict>& last,
                      const std::string& scene_path) {
  if (scene_path.empty()) return {};
  std::string not_asymptotic, assumed, wide;
  for (const FigureVerdict& v : last) {
    if (!headline_verdict_figure(*v.column)) continue;
    for (const auto& [bar, label] : {std::pair{&v.a, &pair.a}, std::pair{&v.b, &pair.b}}) {
      if (bar->levels > 0 && !bar->asymptotic && not_asymptotic.empty()) not_asymptotic = *label;
      if (bar->order_assumed && assumed.empty()) assumed = *label;
    }
    if (v.verdict.verdict == Verdict::unresolved && wide.empty()) {
      wide = v.a.estimate > v.b.estimate ? pair.a : pair.b;
    }
  }
  if (!not_asymptotic.empty()) {
    return "next: " + not_asymptotic +
           "'s step error is not in the asymptotic range at its step; `clothcmp sweep " +
           scene_path + "` measures it against the step";
  }
  if (!assumed.empty()) {
    return "next: refine " + assumed + " twice for an observed order (" + assumed +
           ":refine=2 in the scene's compare.runs, or --solvers)";
  }
  if (!wide.empty()) {
    return "next: " + wide + "'s bars are the wider: compare it at a smaller step (e.g. " + wide +
           " with steps_per_frame doubled) to bring them under the tolerance";
  }
  return {};
}

}  // namespace

std::vector<PairHeadline> pair_headlines(const VerdictSources& sources,
                                         const std::vector<PairSeries>& pairs,
                                         const MatchedReport& matched,
                                         const std::string& scene_path) {
  std::vector<PairHeadline> out;
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  for (const PairSeries& pair : pairs) {
    if (pair.metrics.empty()) continue;
    PairHeadline& h = out.emplace_back();
    const std::size_t k = pair.metrics.size() - 1;
    h.title = format_text("%s vs %s at t = %.3f s", pair.a.c_str(), pair.b.c_str(), pair.times[k]);
    if (sources.refinement.empty()) {
      h.lines.push_back(
          "no verdict: nothing was refined (--no-refine, or saved runs); the distances below have "
          "no error bars");
    } else {
      const std::vector<FigureVerdict> last = sources.at(pair, columns, k);
      h.lines.push_back(differ_line(last, sources.phases(pair, columns)));
      open_lines(last, pair.a, pair.b, h.lines);
      if (std::string bars = bars_line(sources, pair, last); !bars.empty()) h.lines.push_back(bars);
      if (std::string next = next_line(pair, last, scene_path); !next.empty()) {
        h.lines.push_back(next);
      }
    }
    if (std::string model = model_line(matched, pair); !model.empty()) {
      h.lines.insert(h.lines.end() - (h.lines.back().starts_with("next:") ? 1 : 0), model);
    }
  }
  return out;
}

std::string headlines_text(const std::vector<PairHeadline>& headlines) {
  std::string text;
  for (const PairHeadline& h : headlines) {
    text += h.title + ":\n";
    for (const std::string& line : h.lines) text += "  " + line + "\n";
  }
  return text;
}

std::string headlines_html(const std::vector<PairHeadline>& headlines) {
  std::string html = "<section id=\"summary-card\" class=\"conclusion\"><h2>Conclusion</h2>\n";
  for (const PairHeadline& h : headlines) {
    html += "<h3>" + html_escape(h.title) + "</h3>\n<ul>\n";
    for (const std::string& line : h.lines) html += "<li>" + html_escape(line) + "</li>\n";
    html += "</ul>\n";
  }
  return html + "</section>\n";
}

}  // namespace clothcmp
