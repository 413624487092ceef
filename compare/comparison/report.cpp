#include "compare/comparison/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <span>
#include <tuple>
#include <utility>

#include "compare/draw/html.h"
#include "compare/draw/palette.h"
#include "compare/draw/plot.h"
#include "compare/figures/figures.h"
#include "core/metrics.h"
#include "core/shape_figures.h"

namespace clothcmp {

namespace {

// Six significant digits, and "0" rather than "-0".
std::string number(double value) {
  if (value == 0.0) value = 0.0;
  return format_text("%.6g", value);
}

std::string vec_text(const Vec3& v) {
  return "(" + number(v.x()) + ", " + number(v.y()) + ", " + number(v.z()) + ")";
}

// Names made unique by appending their position where they repeat (two saved runs of the
// same solver must still be told apart in a legend).
std::vector<std::string> unique_labels(const std::vector<std::string>& names) {
  std::vector<std::string> labels = names;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (std::count(names.begin(), names.end(), names[i]) > 1) {
      labels[i] += " (#" + std::to_string(i + 1) + ")";
    }
  }
  return labels;
}

// ---- data ----------------------------------------------------------------------------

// Every figure of one run at every frame it reached.
struct RunSeries {
  std::vector<double> times;  // s
  std::vector<StateMetrics> states;
};

RunSeries run_series(const Model& model, const SampledRun& run) {
  RunSeries series;
  const std::size_t frames = std::min(run.positions.size(), run.record.samples.size());
  for (std::size_t k = 0; k < frames; ++k) {
    const std::span<const Vec3> v = k < run.velocities.size()
                                        ? std::span<const Vec3>(run.velocities[k])
                                        : std::span<const Vec3>();
    series.times.push_back(run.record.samples[k].time);
    series.states.push_back(state_metrics(model, {run.positions[k], v}));
    run.positions.forget(k);
    if (k < run.velocities.size()) run.velocities.forget(k);
  }
  return series;
}

// Frame k of a run as the run figures read it.
RunFrame run_frame(const RunSeries& series, std::size_t k) {
  return {series.states[k].energies, series.states.front().energies.total(), nullptr,
          &series.states[k]};
}

// A pair is drawn in the colour of the run it compares against the first.
render::Rgb pair_colour(const PairSeries& pair, std::size_t index,
                        const std::vector<SampledRun>& runs) {
  for (std::size_t r = 1; r < runs.size(); ++r) {
    if (runs[r].record.label == pair.b) return palette_colour(Palette::runs, r);
  }
  return palette_colour(Palette::runs, index + 1);
}

// "label (unit)", the unit being the one people are shown.
std::string with_unit(const std::string& label, const FigureUnit& unit) {
  return label + " (" + std::string(unit.shown) + ")";
}

// The phases of a run (core/shape_figures.h's run_phases on its kinetic energy and its
// contact with every collider, as phase_verdicts reads them), as x ranges of time: each
// from its first frame to the next phase's first, the last to the last frame.
std::vector<ShadedRange> phase_ranges(const RunSeries& run) {
  const auto state = [&run](std::size_t k) -> const StateMetrics& { return run.states[k]; };
  const std::vector<NamedPhase> named = state_phases(run.times, state);
  const auto time_at = [&run](int frame) {
    return run.times[std::min<std::size_t>(static_cast<std::size_t>(frame), run.times.size() - 1)];
  };
  std::vector<ShadedRange> ranges;
  for (const auto& [name, range] : named) {
    ranges.push_back({time_at(range.begin), time_at(range.end), name});
  }
  return ranges;
}

// A plot of a figure against time, for the page, shaded with `phases`; `text` gives its
// title and y label.
Plot time_plot(std::string_view title, const FigureText& text,
               const std::vector<ShadedRange>& phases) {
  Plot plot;
  plot.title = capitalised(title);
  plot.x = {"time (s)", AxisScale::linear, true};
  // Strain lives within a decade once the cloth is loaded (about 10 %): a log axis, chosen
  // for its near-zero fall, would squeeze the spread that matters.
  plot.y = {with_unit(std::string(text.quantity), text.unit),
            text.group == FigureGroup::strain ? AxisScale::linear : AxisScale::automatic};
  plot.shaded = phases;
  return plot;
}

// A line of values against time (s), broken where a value is not finite.
PlotSeries time_trace(const std::string& name, render::Rgb colour, const std::vector<double>& times,
                      const std::vector<double>& values, bool failed) {
  PlotSeries trace;
  trace.name = name;
  trace.colour = colour;
  trace.failed = failed;
  for (std::size_t i = 0; i < std::min(times.size(), values.size()); ++i) {
    PlotPoint& point = trace.points.emplace_back();
    point.x = times[i];
    point.y = values[i];
  }
  return trace;
}

// One plot of a run figure column, a line per run.
Plot run_plot(const RunColumn& column, const std::vector<RunSeries>& series,
              const std::vector<std::string>& labels, const std::vector<SampledRun>& runs,
              const std::vector<ShadedRange>& phases) {
  const FigureText& text = column.row->text;
  Plot plot = time_plot(column.label, text, phases);
  for (std::size_t r = 0; r < series.size(); ++r) {
    std::vector<double> values;
    for (std::size_t k = 0; k < series[r].states.size(); ++k) {
      values.push_back(text.unit.scale * column.value(run_frame(series[r], k)));
    }
    plot.series.push_back(time_trace(labels[r], palette_colour(Palette::runs, r), series[r].times,
                                     values, runs[r].record.failure.failed));
  }
  return plot;
}

// The band of a pair figure's trace: value -+ half-width (in the shown unit), the lower
// limit at least 0 (a distance is never negative), where the half-width is finite.
void set_error_band(PlotSeries& trace, const std::vector<double>& half_widths, double scale) {
  for (std::size_t k = 0; k < std::min(trace.points.size(), half_widths.size()); ++k) {
    PlotPoint& point = trace.points[k];
    const double half = scale * half_widths[k];
    if (!std::isfinite(half) || !std::isfinite(point.y)) continue;
    point.lower = std::max(0.0, point.y - half);
    point.upper = point.y + half;
  }
}

// What the plots are drawn with besides the runs: the first run's phases, each pair's
// error bands.
struct PlotContext {
  std::vector<ShadedRange> phases;
  const std::vector<PairErrorBands>* error_bands = nullptr;
};

// One plot of a pair figure, a line per pair, with its error band where there is one.
Plot pair_plot(const PairFigure& figure, const std::vector<PairSeries>& pairs,
               const std::vector<std::string>& pair_labels, const std::vector<SampledRun>& runs,
               const PlotContext& context) {
  const FigureText& text = figure.text;
  Plot plot = time_plot(text.label, text, context.phases);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    std::vector<double> values;
    for (const PairMetrics& m : pairs[p].metrics)
      values.push_back(text.unit.scale * figure.value(m));
    PlotSeries& trace = plot.series.emplace_back(
        time_trace(pair_labels[p], pair_colour(pairs[p], p, runs), pairs[p].times, values, false));
    if (p >= context.error_bands->size()) continue;
    const PairErrorBands& bands = (*context.error_bands)[p];
    if (const auto band = bands.find(std::string(text.name)); band != bands.end()) {
      set_error_band(trace, band->second, text.unit.scale);
    }
  }
  return plot;
}

// Whether a plot draws an error band anywhere.
bool has_error_band(const Plot& plot) {
  for (const PlotSeries& series : plot.series) {
    for (const PlotPoint& p : series.points) {
      if (std::isfinite(p.lower) && std::isfinite(p.upper)) return true;
    }
  }
  return false;
}

// The report's sections of plots: each shows the plotted figures of its group (pair
// figures, a line per pair, then run figures, a line per run).
struct PlotSection {
  FigureGroup group;
  const char* id;
  const char* title;
  const char* none;  // said when the section has no plot
};
constexpr std::array<PlotSection, 5> kPlotSections = {{
    {FigureGroup::energy, "energy", "Energy", "No energy to plot."},
    {FigureGroup::distance, "differences", "Position differences", "No pair of runs to compare."},
    {FigureGroup::contact, "contact", "Contact and penetration", "The scene has no collider."},
    {FigureGroup::strain, "strain", "Strain", "No spring carries force."},
    {FigureGroup::shape, "shape", "Shape (independent of which vertex is where)",
     "No shape figure to plot."},
}};

// ---- sections ------------------------------------------------------------------------

void row(std::string& html, const std::string& name, const std::string& value) {
  html += "<tr><th>" + html_escape(name) + "</th><td>" + html_escape(value) + "</td></tr>\n";
}

std::string scene_section(const SceneDef& scene, const Model& model) {
  const ClothDef& c = scene.cloth;
  std::string html = "<section id=\"scene\"><h2>Scene</h2>\n<table class=\"keys\">\n";
  row(html, "source", scene.source.empty() ? "(built in code)" : scene.source);
  row(html, "grid",
      std::to_string(c.num_width_points) + " x " + std::to_string(c.num_height_points) +
          " points, " + number(c.width) + " m x " + number(c.height) + " m, " +
          (c.orientation == Orientation::horizontal ? "horizontal" : "vertical"));
  row(html, "vertices / springs / triangles",
      std::to_string(model.vertex_count()) + " / " + std::to_string(model.springs.size()) + " / " +
          std::to_string(model.triangles.size()));
  std::string kinds;
  for (int k = 0; k < kSpringKindCount; ++k) {
    if (!model.kind_enabled[k]) continue;
    if (!kinds.empty()) kinds += ", ";
    kinds += std::string(spring_kind_name(static_cast<SpringKind>(k))) + " " +
             number(model.kind_stiffness[k]) + " N/m";
  }
  row(html, "ks", number(c.ks) + " N/m");
  row(html, "enabled springs", kinds.empty() ? "none" : kinds);
  row(html, "damping", number(c.damping) + " % per step");
  row(html, "density", number(c.density) + " kg/m^2");
  row(html, "thickness", number(c.thickness) + " m");
  row(html, "pinned vertices", std::to_string(model.pinned_indices.size()));
  row(html, "dt",
      number(scene.step_dt()) + " s (" + std::to_string(scene.steps_per_frame()) +
          " steps per frame)");
  row(html, "frames",
      std::to_string(scene.frame_count()) + " at " + number(scene.simulation.frames_per_second) +
          " per s, " + number(scene.simulation.duration) + " s");
  row(html, "gravity", vec_text(scene.simulation.gravity) + " m/s^2");
  for (std::size_t i = 0; i < scene.spheres.size(); ++i) {
    const SphereDef& s = scene.spheres[i];
    row(html, "sphere " + std::to_string(i),
        "centre " + vec_text(s.origin) + " m, radius " + number(s.radius) + " m, friction " +
            number(s.friction));
  }
  for (std::size_t i = 0; i < scene.planes.size(); ++i) {
    const PlaneDef& p = scene.planes[i];
    row(html, "plane " + std::to_string(i),
        "point " + vec_text(p.point) + " m, normal " + vec_text(p.normal) + ", friction " +
            number(p.friction));
  }
  if (scene.spheres.empty() && scene.planes.empty()) row(html, "colliders", "none");
  row(html, "mycloth",
      std::string("deformation cap ") +
          (scene.mycloth.deformation_cap ? number(scene.mycloth.deformation_cap_ratio) : "off") +
          ", bending scale " + number(scene.mycloth.bending_scale) + ", self-collision " +
          (scene.mycloth.self_collision ? "on" : "off"));
  html += "</table></section>\n";
  return html;
}

// Indented JSON with arrays of scalars on one line, so a run's settings stay short.
void settings_text(const nlohmann::json& j, int indent, std::string& out) {
  const auto scalar = [](const nlohmann::json& v) {
    return v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  };
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  if (j.is_object() && !j.empty()) {
    out += "{\n";
    bool first = true;
    for (const auto& [key, value] : j.items()) {
      out += first ? "" : ",\n";
      first = false;
      out += pad + scalar(key) + ": ";
      settings_text(value, indent + 2, out);
    }
    out += "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "}";
  } else if (j.is_array() && !j.empty()) {
    const bool flat =
        std::none_of(j.begin(), j.end(), [](const nlohmann::json& v) { return v.is_structured(); });
    out += flat ? "[" : "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (i > 0) out += flat ? ", " : ",\n";
      if (flat) {
        out += scalar(j[i]);
      } else {
        out += pad;
        settings_text(j[i], indent + 2, out);
      }
    }
    out += flat ? "]" : "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "]";
  } else {
    out += scalar(j);
  }
}

std::string runs_section(const std::vector<SampledRun>& runs, const std::vector<RunSeries>& series,
                         const std::vector<std::string>& labels) {
  std::string html =
      "<section id=\"runs\"><h2>Runs</h2>\n<table class=\"data\">\n<tr><th>run</th>"
      "<th>solver</th><th>specification</th><th>status</th><th>wall time "
      "(s)</th><th>steps</th><th>frames</th></tr>\n";
  std::string cards = "<div class=\"cards\">\n";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const RunRecord& record = runs[r].record;
    std::string status = "ok";
    if (record.failure.failed) {
      status = "failed at t = " + number(record.failure.time) + " s";
      if (record.failure.vertex >= 0) status += ", vertex " + std::to_string(record.failure.vertex);
      if (!record.failure.reason.empty()) status += ": " + record.failure.reason;
    }
    const std::string swatch = format_text("<span class=\"swatch\" style=\"background:%s\"></span>",
                                           hex_colour(palette_colour(Palette::runs, r)).c_str());
    html += format_text(
        "<tr><td>%s%s</td><td>%s</td><td><code>%s</code></td><td class=\"%s\">%s</td><td "
        "class=\"num\">%.3f</td><td class=\"num\">%lld</td>"
        "<td class=\"num\">%zu</td></tr>\n",
        swatch.c_str(), html_escape(labels[r]).c_str(), html_escape(record.solver).c_str(),
        html_escape(record.spec).c_str(), record.failure.failed ? "failed" : "ok",
        html_escape(status).c_str(), record.wall_seconds, static_cast<long long>(record.steps),
        series[r].states.size());
    std::string settings;
    settings_text(record.settings.is_null() ? nlohmann::json::object() : record.settings, 0,
                  settings);
    cards += "<details class=\"card\"><summary>" + swatch + html_escape(labels[r]) +
             " settings</summary><pre>" + html_escape(settings) + "</pre></details>\n";
  }
  html += "</table>\n" + cards + "</div></section>\n";
  return html;
}

std::string pictures_section(const std::vector<ReportImage>& images, const std::string& animation) {
  std::string html = "<section id=\"pictures\"><h2>Pictures</h2>\n";
  if (images.empty()) html += "<p>No pictures were drawn.</p>\n";
  if (!animation.empty()) {
    html += "<p>The whole run, side by side: <a href=\"" + html_escape(animation) + "\">" +
            html_escape(animation) + "</a>.</p>\n";
  }
  for (const ReportImage& image : images) {
    const std::string caption = html_escape(image.caption);
    html += "<figure><img src=\"data:image/png;base64," + base64_encode(image.png_bytes) +
            "\" alt=\"" + caption + "\"><figcaption>" + caption + "</figcaption></figure>\n";
  }
  html += "</section>\n";
  return html;
}

// What the shading means: said once, above the first section's plots.
std::string shading_note(const std::vector<ShadedRange>& phases, const std::string& run) {
  if (phases.empty()) return "";
  return "<p>Shaded behind every plot: the phases of " + html_escape(run) +
         " (fall, impact, settling, rest), read from its kinetic energy and contact. A "
         "plot of values that are never negative and span more than two decades has a log "
         "axis.</p>\n";
}

std::string plots_section(const std::vector<SampledRun>& runs, const std::vector<PairSeries>& pairs,
                          const std::vector<RunSeries>& series,
                          const std::vector<std::string>& labels,
                          const std::vector<PairErrorBands>& error_bands) {
  std::vector<std::string> names;
  for (const PairSeries& p : pairs) names.push_back(p.b + " vs " + p.a);
  const std::vector<std::string> pair_labels = unique_labels(names);
  // Every state is measured with one model: any of them gives the colliders and kinds.
  const StateMetrics layout =
      !series.empty() && !series[0].states.empty() ? series[0].states.front() : StateMetrics{};
  const std::vector<RunColumn> run_figure_columns = run_columns(RunView::metrics, layout);
  const PlotContext context{series.empty() ? std::vector<ShadedRange>{} : phase_ranges(series[0]),
                            &error_bands};
  std::string note = labels.empty() ? "" : shading_note(context.phases, labels[0]);

  std::string html;
  for (const PlotSection& section : kPlotSections) {
    std::string plots;
    bool bands = false;
    if (!pairs.empty()) {
      for (const PairFigure& figure : pair_figures()) {
        if (figure.shown && figure.text.group == section.group) {
          const Plot plot = pair_plot(figure, pairs, pair_labels, runs, context);
          bands = bands || has_error_band(plot);
          plots += plot_svg(plot);
        }
      }
    }
    for (const RunColumn& column : run_figure_columns) {
      if (column.row->plotted && column.row->text.group == section.group) {
        plots += plot_svg(run_plot(column, series, labels, runs, context.phases));
      }
    }
    html += format_text("<section id=\"%s\"><h2>%s</h2>\n", section.id, section.title);
    if (!plots.empty()) html += std::exchange(note, "");
    if (bands) {
      html +=
          "<p>Around each line, translucent: its error bar e_a + e_b from step refinement, "
          "where both runs have one.</p>\n";
    }
    html += plots.empty() ? "<p>" + std::string(section.none) + "</p>\n"
                          : "<div class=\"plots\">\n" + plots + "</div>\n";
    html += "</section>\n";
  }
  return html;
}

// The runs at their last frame: the headline figures of their records.
std::string runs_table(const std::vector<SampledRun>& runs, const std::vector<RunSeries>& series,
                       const std::vector<std::string>& labels) {
  std::vector<RunColumn> columns;
  for (RunColumn& column : run_columns(RunView::record)) {
    if (column.row->headline) columns.push_back(std::move(column));
  }
  std::string html =
      "<h3>Runs at their last frame</h3>\n<table class=\"data\">\n"
      "<tr><th>run</th><th>last frame</th><th>time (s)</th>";
  for (const RunColumn& column : columns) {
    html += "<th>" + html_escape(with_unit(column.label, column.row->text.unit)) + "</th>";
  }
  html += "</tr>\n";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const std::vector<FrameSample>& samples = runs[r].record.samples;
    const std::size_t frames = std::min(series[r].states.size(), samples.size());
    if (frames == 0) {
      html += "<tr><td>" + html_escape(labels[r]) + "</td><td colspan=\"" +
              std::to_string(2 + columns.size()) + "\">no frame</td></tr>\n";
      continue;
    }
    const FrameSample& last = samples[frames - 1];
    const RunFrame frame{last.energies, samples.front().energies.total(), &last.figures, nullptr};
    html += "<tr><td>" + html_escape(labels[r]) + "</td><td class=\"num\">" +
            std::to_string(last.frame) + "</td><td class=\"num\">" + number(last.time) + "</td>";
    for (const RunColumn& column : columns) {
      html += "<td class=\"num\">" + number(column.row->text.unit.scale * column.value(frame)) +
              "</td>";
    }
    html += "</tr>\n";
  }
  html += "</table>\n";
  return html;
}

// Whom a metrics column is of, in a pair's table.
std::string of_text(const MetricsColumn& column, const PairSeries& pair) {
  switch (column.of) {
    case Of::pair:
      return "";
    case Of::a:
      return pair.a;
    case Of::b:
      return pair.b;
    case Of::difference:
      return "b - a";
    case Of::relative_difference:
      return "(b - a) / initial total energy of a";
  }
  return "";
}

// A pair's figures as summary.json has them (the same columns and extents), each row
// beside its other runs' and differences: pair figures first, then run figures in table
// order, per instance, of a, of b, b - a.
std::string pair_table(const PairSeries& pair, const std::vector<MetricsColumn>& columns,
                       const Model& model) {
  std::string html = "<h3>" + html_escape(pair.a) + " vs " + html_escape(pair.b) + "</h3>\n";
  if (pair.metrics.empty()) return html + "<p>No common frame.</p>\n";
  const std::vector<FigureExtent> extents = figure_extents(pair, columns);
  const auto key = [&](std::size_t c) {
    const MetricsColumn& column = columns[c];
    const std::ptrdiff_t row =
        column.pair ? column.pair - pair_figures().data() : column.run.row - run_figures().data();
    return std::make_tuple(column.pair ? 0 : 1, row, column.run.instance,
                           static_cast<int>(column.of));
  };
  std::vector<std::size_t> order;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (!columns[c].text().is_index) order.push_back(c);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return key(x) < key(y); });
  html += format_text(
      "<table class=\"data\">\n<tr><th>figure</th><th>of</th><th>unit</th><th>last frame "
      "(%lld)</th><th>max over time</th><th>at frame</th><th>at time (s)</th></tr>\n",
      static_cast<long long>(pair.frames.back()));
  for (const std::size_t c : order) {
    const MetricsColumn& column = columns[c];
    const FigureUnit unit = column.unit();
    const FigureExtent& extent = extents[c];
    html += "<tr><td>" + html_escape(column.label()) + "</td><td>" +
            html_escape(of_text(column, pair)) + "</td><td>" +
            html_escape(std::string(unit.shown)) + "</td><td class=\"num\">" +
            number(unit.scale * extent.last) + "</td><td class=\"num\">" +
            number(unit.scale * extent.max) + "</td><td class=\"num\">" +
            std::to_string(extent.max_frame) + "</td><td class=\"num\">" +
            number(static_cast<double>(extent.max_frame) * model.frame_interval) + "</td></tr>\n";
  }
  html += "</table>\n";
  return html;
}

std::string summary_section(const Model& model, const std::vector<SampledRun>& runs,
                            const std::vector<PairSeries>& pairs,
                            const std::vector<RunSeries>& series,
                            const std::vector<std::string>& labels) {
  std::string html = "<section id=\"summary\"><h2>Summary</h2>\n";
  html += runs_table(runs, series, labels);
  const std::vector<MetricsColumn> columns = metrics_columns(pairs);
  for (const PairSeries& pair : pairs) html += pair_table(pair, columns, model);
  html += "</section>\n";
  return html;
}

}  // namespace

std::string report_html(const SceneDef& scene, const Model& model,
                        const std::vector<SampledRun>& runs, const std::vector<PairSeries>& pairs,
                        const std::vector<ReportImage>& images, const ReportSections& sections) {
  std::vector<std::string> names;
  std::vector<RunSeries> series;
  for (const SampledRun& run : runs) {
    names.push_back(run.record.label);
    series.push_back(run_series(model, run));
  }
  const std::vector<std::string> labels = unique_labels(names);
  const std::string title =
      "clothcmp comparison" + (scene.source.empty() ? std::string() : ": " + scene.source);

  std::string body = "<h1>" + html_escape(title) + "</h1>\n";
  std::string solver_list;
  for (const std::string& label : labels) solver_list += (solver_list.empty() ? "" : ", ") + label;
  body += "<p>" + std::to_string(runs.size()) + " runs (" + html_escape(solver_list) + "), " +
          std::to_string(pairs.size()) + " pairs; " + std::to_string(model.vertex_count()) +
          " vertices, frames every " + number(model.frame_interval) + " s.</p>\n";
  body += "<nav>";
  if (!sections.summary_card.empty()) body += "<a href=\"#summary-card\">conclusion</a> | ";
  body += "<a href=\"#pictures\">pictures</a>";
  if (sections.verdict.find("id=\"verdict\"") != std::string::npos) {
    body += " | <a href=\"#verdict\">verdict</a>";
  }
  for (const PlotSection& section : kPlotSections) {
    body += format_text(" | <a href=\"#%s\">%s</a>", section.id, section.id);
  }
  body +=
      " | <a href=\"#summary\">figures</a> | <a href=\"#scene\">scene</a> | <a "
      "href=\"#runs\">solvers</a></nav>\n";
  body += sections.summary_card;
  body += pictures_section(images, sections.animation);
  body += sections.verdict;
  body += plots_section(runs, pairs, series, labels, sections.error_bands);
  body += summary_section(model, runs, pairs, series, labels);
  body += "<details><summary>Scene</summary>\n" + scene_section(scene, model) + "</details>\n";
  body += runs_section(runs, series, labels);
  return html_page(title, body, {.spaced = true});
}

}  // namespace clothcmp
