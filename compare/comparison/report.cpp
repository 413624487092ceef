#include "compare/comparison/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <span>
#include <tuple>

#include "compare/draw/html.h"
#include "compare/figures/figures.h"
#include "core/metrics.h"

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

// Distinct colours, readable on white; solver k gets colour k.
constexpr std::array<const char*, 10> kPalette = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                                  "#9467bd", "#8c564b", "#e377c2", "#17becf",
                                                  "#7f7f7f", "#bcbd22"};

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

// ---- plots ---------------------------------------------------------------------------

struct Line {
  std::string name;
  std::string colour;
  std::vector<double> x;  // s
  std::vector<double> y;  // in the plot's unit
  bool failed = false;    // the run stopped early: its end is marked with a cross
};

struct Plot {
  std::string title;
  std::string y_label;  // quantity and unit
  std::vector<Line> lines;
};

// Heckbert's "nice numbers" (Graphics Gems, 1990): 1, 2 or 5 times a power of ten.
double nice_number(double x, bool round) {
  const double exponent = std::floor(std::log10(x));
  const double fraction = x / std::pow(10.0, exponent);
  double nice;
  if (round) {
    nice = fraction < 1.5 ? 1.0 : fraction < 3.0 ? 2.0 : fraction < 7.0 ? 5.0 : 10.0;
  } else {
    nice = fraction <= 1.0 ? 1.0 : fraction <= 2.0 ? 2.0 : fraction <= 5.0 ? 5.0 : 10.0;
  }
  return nice * std::pow(10.0, exponent);
}

struct Axis {
  double lo = 0.0;
  double hi = 1.0;
  double step = 0.2;

  std::vector<double> ticks() const {
    std::vector<double> values;
    const int n = static_cast<int>(std::lround((hi - lo) / step));
    for (int i = 0; i <= n; ++i) {
      const double v = lo + i * step;
      values.push_back(std::abs(v) < 1e-9 * step ? 0.0 : v);
    }
    return values;
  }

  // Tick labels with as many decimals as the step needs, or %g for extreme scales.
  std::string label(double v) const {
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    if (step < 1e-4 || magnitude >= 1e6) return format_text("%.3g", v);
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
    return format_text("%.*f", decimals, v);
  }
};

Axis nice_axis(double lo, double hi) {
  // A constant (or constant to rounding) series gets a band around its value.
  if (!(hi - lo > 1e-9 * std::max(std::abs(lo), std::abs(hi)))) {
    const double pad = lo == 0.0 ? 1.0 : 0.1 * std::abs(lo);
    lo -= pad;
    hi += pad;
  }
  const double step = nice_number(nice_number(hi - lo, false) / 4.0, true);
  return {std::floor(lo / step) * step, std::ceil(hi / step) * step, step};
}

// Rough width of text in px at the plots' 12 px font, enough to lay out a legend.
double text_width(const std::string& text) { return 6.8 * static_cast<double>(text.size()); }

std::string svg_plot(const Plot& plot) {
  constexpr double kWidth = 560.0;
  constexpr double kLeft = 72.0, kRight = 16.0, kPlotHeight = 220.0, kBottom = 46.0;
  constexpr double kLegendRow = 18.0;

  // Legend entries flow left to right, wrapping at the plot's width.
  struct Entry {
    double x, y;
    const Line* line;
  };
  std::vector<Entry> entries;
  double cursor = kLeft, row_y = 38.0;
  for (const Line& line : plot.lines) {
    const std::string name = line.failed ? line.name + " (failed)" : line.name;
    const double w = 30.0 + text_width(name);
    if (cursor > kLeft && cursor + w > kWidth - kRight) {
      cursor = kLeft;
      row_y += kLegendRow;
    }
    entries.push_back({cursor, row_y, &line});
    cursor += w + 12.0;
  }
  const double top = (entries.empty() ? 30.0 : row_y + 12.0) + 6.0;
  const double height = top + kPlotHeight + kBottom;
  const double plot_width = kWidth - kLeft - kRight;

  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (const Line& line : plot.lines) {
    for (std::size_t i = 0; i < std::min(line.x.size(), line.y.size()); ++i) {
      if (!std::isfinite(line.x[i]) || !std::isfinite(line.y[i])) continue;
      x_lo = std::min(x_lo, line.x[i]);
      x_hi = std::max(x_hi, line.x[i]);
      y_lo = std::min(y_lo, line.y[i]);
      y_hi = std::max(y_hi, line.y[i]);
    }
  }
  const bool has_data = x_lo <= x_hi;
  if (!has_data) x_lo = x_hi = y_lo = y_hi = 0.0;
  // Time starts at 0 and ends at the last frame, not at a rounded-up tick.
  Axis x_axis = nice_axis(std::min(x_lo, 0.0), x_hi);
  x_axis.lo = std::min(x_lo, 0.0);
  x_axis.hi = x_hi > x_axis.lo ? x_hi : x_axis.lo + 1.0;
  const Axis y_axis = nice_axis(y_lo, y_hi);
  const auto px = [&](double x) {
    return kLeft + (x - x_axis.lo) / (x_axis.hi - x_axis.lo) * plot_width;
  };
  const auto py = [&](double y) {
    return top + (y_axis.hi - y) / (y_axis.hi - y_axis.lo) * kPlotHeight;
  };

  std::string svg = format_text(
      "<svg class=\"plot\" viewBox=\"0 0 %.0f %.0f\" width=\"%.0f\" height=\"%.0f\" role=\"img\" "
      "aria-label=\"%s\">\n",
      kWidth, height, kWidth, height, html_escape(plot.title).c_str());
  svg += format_text("<text class=\"title\" x=\"%.1f\" y=\"20\">%s</text>\n", kLeft,
                     html_escape(plot.title).c_str());

  // Grid and tick labels.
  for (const double t : y_axis.ticks()) {
    const double y = py(t);
    svg += format_text("<line class=\"grid\" x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>",
                       kLeft, y, kLeft + plot_width, y);
    svg += format_text("<text class=\"tick\" x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%s</text>\n",
                       kLeft - 6.0, y + 4.0, y_axis.label(t).c_str());
  }
  for (const double t : x_axis.ticks()) {
    if (t > x_axis.hi + 1e-9 * x_axis.step) break;
    const double x = px(t);
    svg += format_text("<line class=\"grid\" x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>", x,
                       top, x, top + kPlotHeight);
    svg +=
        format_text("<text class=\"tick\" x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
                    x, top + kPlotHeight + 16.0, x_axis.label(t).c_str());
  }
  svg +=
      format_text("<rect class=\"frame\" x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\"/>\n",
                  kLeft, top, plot_width, kPlotHeight);
  svg += format_text(
      "<text class=\"label\" x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">time (s)</text>\n",
      kLeft + plot_width / 2.0, top + kPlotHeight + 36.0);
  svg += format_text(
      "<text class=\"label\" x=\"16\" y=\"%.1f\" text-anchor=\"middle\" "
      "transform=\"rotate(-90 16 %.1f)\">%s</text>\n",
      top + kPlotHeight / 2.0, top + kPlotHeight / 2.0, html_escape(plot.y_label).c_str());
  if (!has_data) {
    svg += format_text(
        "<text class=\"label\" x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">no data</text>\n",
        kLeft + plot_width / 2.0, top + kPlotHeight / 2.0);
  }

  // Lines, broken where a value is not finite.
  for (const Line& line : plot.lines) {
    const std::string name = html_escape(line.name);
    std::string points;
    int count = 0;
    double last_x = NAN, last_y = NAN;
    const auto flush = [&] {
      if (count == 1) {
        svg += format_text(
            "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2.5\" fill=\"%s\"><title>%s</title></circle>\n",
            last_x, last_y, line.colour.c_str(), name.c_str());
      } else if (count > 1) {
        svg += format_text(
            "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.8\" stroke-opacity=\"0.9\" "
            "points=\"%s\"><title>%s</title></polyline>\n",
            line.colour.c_str(), points.c_str(), name.c_str());
      }
      points.clear();
      count = 0;
    };
    for (std::size_t i = 0; i < std::min(line.x.size(), line.y.size()); ++i) {
      if (!std::isfinite(line.x[i]) || !std::isfinite(line.y[i])) {
        flush();
        continue;
      }
      last_x = px(line.x[i]);
      last_y = py(line.y[i]);
      if (count > 0) points += ' ';
      points += format_text("%.1f,%.1f", last_x, last_y);
      ++count;
    }
    flush();
    if (line.failed && std::isfinite(last_x)) {
      svg += format_text(
          "<path d=\"M%.1f %.1fl8 8m0 -8l-8 8\" stroke=\"%s\" stroke-width=\"2\"><title>%s stopped "
          "here</title></path>\n",
          last_x - 4.0, last_y - 4.0, line.colour.c_str(), name.c_str());
    }
  }

  for (const Entry& e : entries) {
    const std::string name = e.line->failed ? e.line->name + " (failed)" : e.line->name;
    svg += format_text(
        "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"3\"/>"
        "<text class=\"legend\" x=\"%.1f\" y=\"%.1f\">%s</text>\n",
        e.x, e.y - 4.0, e.x + 22.0, e.y - 4.0, e.line->colour.c_str(), e.x + 28.0, e.y,
        html_escape(name).c_str());
  }
  svg += "</svg>\n";
  return svg;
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
std::string pair_colour(const PairSeries& pair, std::size_t index,
                        const std::vector<SampledRun>& runs) {
  for (std::size_t r = 1; r < runs.size(); ++r) {
    if (runs[r].record.label == pair.b) return kPalette[r % kPalette.size()];
  }
  return kPalette[(index + 1) % kPalette.size()];
}

// "label (unit)", the unit being the one people are shown.
std::string with_unit(const std::string& label, const FigureUnit& unit) {
  return label + " (" + std::string(unit.shown) + ")";
}

// One plot of a run figure column, a line per run.
Plot run_plot(const RunColumn& column, const std::vector<RunSeries>& series,
              const std::vector<std::string>& labels, const std::vector<SampledRun>& runs) {
  const FigureText& text = column.row->text;
  Plot plot{capitalised(column.label), with_unit(std::string(text.quantity), text.unit), {}};
  for (std::size_t r = 0; r < series.size(); ++r) {
    Line line{labels[r],
              kPalette[r % kPalette.size()],
              series[r].times,
              {},
              runs[r].record.failure.failed};
    for (std::size_t k = 0; k < series[r].states.size(); ++k) {
      line.y.push_back(text.unit.scale * column.value(run_frame(series[r], k)));
    }
    plot.lines.push_back(std::move(line));
  }
  return plot;
}

// One plot of a pair figure, a line per pair.
Plot pair_plot(const PairFigure& figure, const std::vector<PairSeries>& pairs,
               const std::vector<std::string>& pair_labels, const std::vector<SampledRun>& runs) {
  const FigureText& text = figure.text;
  Plot plot{capitalised(text.label), with_unit(std::string(text.quantity), text.unit), {}};
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    Line line{pair_labels[p], pair_colour(pairs[p], p, runs), pairs[p].times, {}, false};
    for (const PairMetrics& m : pairs[p].metrics)
      line.y.push_back(text.unit.scale * figure.value(m));
    plot.lines.push_back(std::move(line));
  }
  return plot;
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
                                           kPalette[r % kPalette.size()]);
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
    cards += "<div class=\"card\"><h3>" + swatch + html_escape(labels[r]) + " settings</h3><pre>" +
             html_escape(settings) + "</pre></div>\n";
  }
  html += "</table>\n" + cards + "</div></section>\n";
  return html;
}

std::string pictures_section(const std::vector<ReportImage>& images) {
  std::string html = "<section id=\"pictures\"><h2>Pictures</h2>\n";
  if (images.empty()) html += "<p>No pictures were drawn.</p>\n";
  for (const ReportImage& image : images) {
    const std::string caption = html_escape(image.caption);
    html += "<figure><img src=\"data:image/png;base64," + base64_encode(image.png_bytes) +
            "\" alt=\"" + caption + "\"><figcaption>" + caption + "</figcaption></figure>\n";
  }
  html += "</section>\n";
  return html;
}

std::string plots_section(const std::vector<SampledRun>& runs, const std::vector<PairSeries>& pairs,
                          const std::vector<RunSeries>& series,
                          const std::vector<std::string>& labels) {
  std::vector<std::string> names;
  for (const PairSeries& p : pairs) names.push_back(p.b + " vs " + p.a);
  const std::vector<std::string> pair_labels = unique_labels(names);
  // Every state is measured with one model: any of them gives the colliders and kinds.
  const StateMetrics layout =
      !series.empty() && !series[0].states.empty() ? series[0].states.front() : StateMetrics{};
  const std::vector<RunColumn> run_figure_columns = run_columns(RunView::metrics, layout);

  std::string html;
  for (const PlotSection& section : kPlotSections) {
    std::string plots;
    if (!pairs.empty()) {
      for (const PairFigure& figure : pair_figures()) {
        if (figure.shown && figure.text.group == section.group) {
          plots += svg_plot(pair_plot(figure, pairs, pair_labels, runs));
        }
      }
    }
    for (const RunColumn& column : run_figure_columns) {
      if (column.row->plotted && column.row->text.group == section.group) {
        plots += svg_plot(run_plot(column, series, labels, runs));
      }
    }
    html += format_text("<section id=\"%s\"><h2>%s</h2>\n", section.id, section.title);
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
  std::string html = "<h3>" + html_escape(pair.b) + " against " + html_escape(pair.a) + "</h3>\n";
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
                        const std::vector<ReportImage>& images, std::string_view extra_sections) {
  std::vector<std::string> names;
  std::vector<RunSeries> series;
  for (const SampledRun& run : runs) {
    names.push_back(run.record.label);
    series.push_back(run_series(model, run));
  }
  const std::vector<std::string> labels = unique_labels(names);
  const std::string title =
      "clothcmp comparison" + (scene.source.empty() ? std::string() : ": " + scene.source);

  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>" +
      html_escape(title) + "</title>\n";
  html += report_style();
  html += "</head>\n<body>\n<h1>" + html_escape(title) + "</h1>\n";
  std::string solver_list;
  for (const std::string& label : labels) solver_list += (solver_list.empty() ? "" : ", ") + label;
  html += "<p>" + std::to_string(runs.size()) + " runs (" + html_escape(solver_list) + "), " +
          std::to_string(pairs.size()) + " pairs; " + std::to_string(model.vertex_count()) +
          " vertices, frames every " + number(model.frame_interval) + " s.</p>\n";
  html +=
      "<nav><a href=\"#scene\">scene</a> | <a href=\"#runs\">solvers</a> | <a "
      "href=\"#pictures\">pictures</a>";
  for (const PlotSection& section : kPlotSections) {
    html += format_text(" | <a href=\"#%s\">%s</a>", section.id, section.id);
  }
  html += " | <a href=\"#summary\">summary</a>";
  if (extra_sections.find("id=\"verdict\"") != std::string_view::npos) {
    html += " | <a href=\"#verdict\">verdict</a>";
  }
  html += "</nav>\n";
  html += scene_section(scene, model);
  html += runs_section(runs, series, labels);
  html += pictures_section(images);
  html += plots_section(runs, pairs, series, labels);
  html += summary_section(model, runs, pairs, series, labels);
  html += extra_sections;
  html += "</body>\n</html>\n";
  return html;
}

}  // namespace clothcmp
