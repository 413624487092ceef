#include "compare/draw/plot_layout.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/text.h"

namespace clothcmp::plot_shapes {

using render::Rgb;

const char* css_class(Role role) {
  switch (role) {
    case Role::none:
      return "";
    case Role::title:
      return "title";
    case Role::grid:
      return "grid";
    case Role::tick:
      return "tick";
    case Role::frame:
      return "frame";
    case Role::label:
      return "label";
    case Role::legend:
      return "legend";
  }
  return "";
}

void Layout::add_text(double x, double y, std::string content, Role role, double size,
                      Anchor anchor) {
  Shape& s = shapes.emplace_back();
  s.kind = Shape::text;
  s.role = role;
  s.x1 = x;
  s.y1 = y;
  s.size = size;
  s.anchor = anchor;
  s.content = std::move(content);
}

Shape& Layout::add_line(double ax, double ay, double bx, double by, double width, Rgb colour,
                        Role role, bool dashed) {
  Shape& s = shapes.emplace_back();
  s.role = role;
  s.x1 = ax;
  s.y1 = ay;
  s.x2 = bx;
  s.y2 = by;
  s.size = width;
  s.colour = colour;
  s.dashed = dashed;
  return s;
}

Shape& Layout::add_shape(Shape::Kind kind, double x, double y, double size, Rgb colour,
                         std::string title) {
  Shape& s = shapes.emplace_back();
  s.kind = kind;
  s.x1 = x;
  s.y1 = y;
  s.size = size;
  s.colour = colour;
  s.title = std::move(title);
  return s;
}

namespace {

// ---- axes ------------------------------------------------------------------------------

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

// The smallest and largest of the values added; empty (lo > hi) when none was.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

// An axis as drawn: its extent, its ticks and where values go in px.
struct Axis {
  AxisScale scale = AxisScale::linear;
  double lo = 0.0;  // linear: values; log: exponents of ten
  double hi = 1.0;
  double step = 0.2;        // linear: between ticks
  bool spans_data = false;  // linear: hi is the data's end, not a tick
  double start = 0.0;       // px: left, or top of a vertical axis
  double end = 1.0;         // px: right, or bottom
  bool vertical = false;    // values grow upwards

  double to_px(double v) const {
    const double length = end - start;
    if (scale == AxisScale::linear) {
      return vertical ? start + (hi - v) / (hi - lo) * length
                      : start + (v - lo) / (hi - lo) * length;
    }
    const double along = (std::log10(v) - lo) / (hi - lo) * length;
    return vertical ? end - along : start + along;
  }

  std::vector<double> ticks() const {
    std::vector<double> values;
    if (scale == AxisScale::log) {
      for (int d = static_cast<int>(lo); d <= static_cast<int>(hi); ++d) {
        values.push_back(std::pow(10.0, d));
      }
      return values;
    }
    const int n = static_cast<int>(std::lround((hi - lo) / step));
    for (int i = 0; i <= n; ++i) {
      double v = lo + i * step;
      if (std::abs(v) < 1e-9 * step) v = 0.0;
      if (spans_data && v > hi + 1e-9 * step) break;
      values.push_back(v);
    }
    return values;
  }

  // Log: %g. Linear: as many decimals as the step needs, or %.3g for extreme scales.
  std::string label(double v) const {
    if (scale == AxisScale::log) return format_text("%g", v);
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    if (step < 1e-4 || magnitude >= 1e6) return format_text("%.3g", v);
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
    return format_text("%.*f", decimals, v);
  }
};

// A linear axis from a nice tick below `lo` to one above `hi`.
void nice_extent(Axis& axis, double lo, double hi) {
  // A constant (or constant to rounding) series gets a band around its value.
  if (!(hi - lo > 1e-9 * std::max(std::abs(lo), std::abs(hi)))) {
    const double pad = lo == 0.0 ? 1.0 : 0.1 * std::abs(lo);
    lo -= pad;
    hi += pad;
  }
  axis.step = nice_number(nice_number(hi - lo, false) / 4.0, true);
  axis.lo = std::floor(lo / axis.step) * axis.step;
  axis.hi = std::ceil(hi / axis.step) * axis.step;
}

Axis make_axis(const PlotAxis& plot_axis, Range data, double start, double end, bool vertical) {
  Axis axis;
  axis.scale = plot_axis.scale;
  axis.start = start;
  axis.end = end;
  axis.vertical = vertical;
  if (plot_axis.scale == AxisScale::log) {
    // The decades covering the data, or 10^0 to 10^1 without any.
    axis.lo = 0.0;
    axis.hi = 1.0;
    if (data.lo > 0 && std::isfinite(data.lo) && data.hi > 0 && std::isfinite(data.hi)) {
      axis.lo = std::floor(std::log10(data.lo));
      axis.hi = std::ceil(std::log10(data.hi));
      if (axis.hi <= axis.lo) axis.hi = axis.lo + 1;
    }
    return axis;
  }
  if (data.empty()) data.lo = data.hi = 0.0;
  if (!plot_axis.spans_data) {
    nice_extent(axis, data.lo, data.hi);
    return axis;
  }
  const double lo = std::min(data.lo, 0.0);
  nice_extent(axis, lo, data.hi);
  axis.lo = lo;
  axis.hi = data.hi > lo ? data.hi : lo + 1.0;
  axis.spans_data = true;
  return axis;
}

// Whether the axis can show `v`.
bool shows(const PlotAxis& axis, double v) {
  return std::isfinite(v) && (axis.scale == AxisScale::linear || v > 0);
}

// Whether the point is drawn where it is (not a gap, not a cross along the top).
bool placed(const Plot& plot, const PlotPoint& p) {
  return !p.failed && shows(plot.x, p.x) && shows(plot.y, p.y);
}

// ---- layout ----------------------------------------------------------------------------

// The plot area, px.
struct Frame {
  double left, right, top, bottom;
};

// Page style: 560 px wide, the plot area 220 px high below the legend rows.
constexpr double kPageWidth = 560, kPageLeft = 72, kPageRight = 16, kPagePlotHeight = 220,
                 kPageBottom = 46, kPageLegendRow = 18;
// Figure style: 900 x 560 px, the legend in the right margin.
constexpr double kFigureWidth = 900, kFigureHeight = 560, kFigureLeft = 80, kFigureRight = 250,
                 kFigureTop = 50, kFigureBottom = 60;

std::string legend_name(const PlotSeries& series) {
  return series.failed ? series.name + " (failed)" : series.name;
}

// Rough width of text in px at the plots' 12 px font, enough to lay out a legend.
double text_width(const std::string& text) { return 6.8 * static_cast<double>(text.size()); }

// Page style: where each series' legend entry goes (its text's baseline), flowing left to
// right and wrapping at the plot's width.
std::vector<std::array<double, 2>> flow_legend(const Plot& plot) {
  std::vector<std::array<double, 2>> spots;
  double cursor = kPageLeft, row_y = 38.0;
  for (const PlotSeries& series : plot.series) {
    const double w = 30.0 + text_width(legend_name(series));
    if (cursor > kPageLeft && cursor + w > kPageWidth - kPageRight) {
      cursor = kPageLeft;
      row_y += kPageLegendRow;
    }
    spots.push_back({cursor, row_y});
    cursor += w + 12.0;
  }
  return spots;
}

// Title, grid, ticks, the frame and the axis labels. The figure style draws the x ticks
// first, the page style the y ticks.
void add_axes(Layout& layout, const Plot& plot, const Frame& f, const Axis& x, const Axis& y,
              bool has_data) {
  const bool page = plot.style == PlotStyle::page;
  layout.add_text(f.left, page ? 20 : 28, plot.title, Role::title, 16);
  const auto x_ticks = [&] {
    for (const double t : x.ticks()) {
      const double px = x.to_px(t);
      layout.add_line(px, f.top, px, f.bottom, 1, kGridColour, Role::grid);
      layout.add_text(px, f.bottom + (page ? 16 : 18), x.label(t), Role::tick, 12, Anchor::middle);
    }
  };
  const auto y_ticks = [&] {
    for (const double t : y.ticks()) {
      const double py = y.to_px(t);
      layout.add_line(f.left, py, f.right, py, 1, kGridColour, Role::grid);
      layout.add_text(f.left - 6, py + 4, y.label(t), Role::tick, 12, Anchor::end);
    }
  };
  if (!page) {
    x_ticks();
    y_ticks();
    layout.add_line(f.left, f.bottom, f.right, f.bottom, 1.2, kInk);
    layout.add_line(f.left, f.bottom, f.left, f.top, 1.2, kInk);
    layout.add_text((f.left + f.right) / 2, f.bottom + 42, plot.x.label, Role::label, 13,
                    Anchor::middle);
    layout.add_text(f.left - 70, f.top - 10, plot.y.label, Role::label, 13);
    return;
  }
  y_ticks();
  x_ticks();
  Shape& box = layout.add_shape(Shape::rect, f.left, f.top, 1, kInk, "");
  box.role = Role::frame;
  box.x2 = f.right - f.left;
  box.y2 = f.bottom - f.top;
  const double middle_x = f.left + (f.right - f.left) / 2.0;
  const double middle_y = f.top + (f.bottom - f.top) / 2.0;
  layout.add_text(middle_x, f.bottom + 36.0, plot.x.label, Role::label, 12, Anchor::middle);
  layout.add_text(16, middle_y, plot.y.label, Role::label, 12, Anchor::middle);
  layout.shapes.back().vertical = true;
  if (!has_data) layout.add_text(middle_x, middle_y, "no data", Role::label, 12, Anchor::middle);
}

// A trace: a polyline per unbroken stretch of points, a dot for a lone point, and a cross
// at the last point shown if the run failed.
void add_trace(Layout& layout, const Plot& plot, const PlotSeries& series, const Axis& x,
               const Axis& y) {
  std::vector<std::array<double, 2>> stretch;
  const auto flush = [&] {
    if (stretch.size() == 1) {
      layout.add_shape(Shape::disc, stretch[0][0], stretch[0][1], 2.5, series.colour, series.name);
    } else if (stretch.size() > 1) {
      Shape& line = layout.add_line(0, 0, 0, 0, 1.8, series.colour, Role::none, series.dashed);
      line.kind = Shape::polyline;
      line.points = std::move(stretch);
      line.opacity = 0.9;
      line.title = series.name;
    }
    stretch.clear();
  };
  double last_x = NAN, last_y = NAN;
  for (const PlotPoint& p : series.points) {
    if (!placed(plot, p)) {
      flush();
      continue;
    }
    last_x = x.to_px(p.x);
    last_y = y.to_px(p.y);
    stretch.push_back({last_x, last_y});
  }
  flush();
  if (series.failed && std::isfinite(last_x)) {
    layout.add_shape(Shape::cross, last_x, last_y, 2, series.colour, series.name + " stopped here");
  }
}

// Marks: a dot per placed point joined to the previous one, a cross along the top edge per
// failed point; the rings go to `rings`, to be drawn over every series.
void add_marks(Layout& layout, std::vector<Shape>& rings, const Plot& plot,
               const PlotSeries& series, const Axis& x, const Axis& y, const Frame& f) {
  const double failed_y = f.top - 4;
  double last_x = NAN, last_y = NAN;
  for (const PlotPoint& p : series.points) {
    if (!shows(plot.x, p.x)) continue;
    const double px = x.to_px(p.x);
    if (!placed(plot, p)) {
      layout.add_shape(Shape::cross, px, failed_y, 1.6, kFailedColour, p.tooltip + ": failed");
      continue;
    }
    const double py = y.to_px(p.y);
    if (std::isfinite(last_x)) {
      layout.add_line(last_x, last_y, px, py, 1.8, series.colour, Role::none, series.dashed);
    }
    const Shape dot = layout.add_shape(Shape::disc, px, py, 3.5, series.colour, p.tooltip);
    if (p.ringed) {
      Shape& ring = rings.emplace_back(dot);
      ring.kind = Shape::ring;
      ring.size = 7;
      ring.colour = kInk;
      ring.title = p.tooltip + " (" + plot.ring_meaning + ")";
    }
    last_x = px;
    last_y = py;
  }
}

// Figure style: the legend down the right margin, then the marks' ring and cross.
void add_column_legend(Layout& layout, const Plot& plot, const Frame& f) {
  double ly = f.top + 10;
  const double lx = f.right + 20;
  for (const PlotSeries& series : plot.series) {
    layout.add_line(lx, ly, lx + 24, ly, 2, series.colour, Role::none, series.dashed);
    layout.add_text(lx + 30, ly + 4, legend_name(series), Role::legend, 12);
    ly += 20;
  }
  if (!plot.marks_legend) return;
  ly += 6;
  layout.add_shape(Shape::ring, lx + 12, ly, 7, kInk, "");
  layout.add_text(lx + 30, ly + 4, plot.ring_meaning, Role::legend, 12);
  ly += 20;
  layout.add_shape(Shape::cross, lx + 12, ly, 1.6, kFailedColour, "");
  layout.add_text(lx + 30, ly + 4, "failed (top edge)", Role::legend, 12);
}

}  // namespace

Layout layout_plot(const Plot& plot) {
  const bool page = plot.style == PlotStyle::page;
  std::vector<std::array<double, 2>> legend;
  if (page) legend = flow_legend(plot);
  Layout layout;
  Frame f{kFigureLeft, kFigureWidth - kFigureRight, kFigureTop, kFigureHeight - kFigureBottom};
  layout.width = kFigureWidth;
  layout.height = kFigureHeight;
  if (page) {
    const double top = (legend.empty() ? 30.0 : legend.back()[1] + 12.0) + 6.0;
    f = {kPageLeft, kPageWidth - kPageRight, top, top + kPagePlotHeight};
    layout.width = kPageWidth;
    layout.height = f.bottom + kPageBottom;
  }

  // A trace's points count where both their values are shown; marks' values each on its
  // own (a failed point's x, where it is crossed, but not its y).
  Range x_data, y_data;
  for (const PlotSeries& series : plot.series) {
    const bool marks = series.drawing == SeriesDrawing::marks;
    for (const PlotPoint& p : series.points) {
      if (marks ? shows(plot.x, p.x) : placed(plot, p)) x_data.add(p.x);
      if (marks ? !p.failed && shows(plot.y, p.y) : placed(plot, p)) y_data.add(p.y);
    }
  }
  const Axis x = make_axis(plot.x, x_data, f.left, f.right, false);
  const Axis y = make_axis(plot.y, y_data, f.top, f.bottom, true);
  add_axes(layout, plot, f, x, y, !y_data.empty());

  std::vector<Shape> rings;
  for (const PlotSeries& series : plot.series) {
    if (series.drawing == SeriesDrawing::trace) {
      add_trace(layout, plot, series, x, y);
    } else {
      add_marks(layout, rings, plot, series, x, y, f);
    }
  }
  layout.shapes.insert(layout.shapes.end(), rings.begin(), rings.end());

  if (!page) {
    add_column_legend(layout, plot, f);
    return layout;
  }
  for (std::size_t i = 0; i < legend.size(); ++i) {
    const PlotSeries& series = plot.series[i];
    const auto [lx, ly] = legend[i];
    layout.add_line(lx, ly - 4.0, lx + 22.0, ly - 4.0, 3, series.colour, Role::none, series.dashed);
    layout.add_text(lx + 28.0, ly, legend_name(series), Role::legend, 12);
  }
  return layout;
}

// A cross as its two strokes, the second carrying the tooltip.
std::array<Shape, 2> cross_strokes(const Shape& cross) {
  std::array<Shape, 2> strokes;
  for (int k = 0; k < 2; ++k) {
    const double sign = k == 0 ? 1 : -1;
    Shape& s = strokes[k];
    s.x1 = cross.x1 - kCrossHalf;
    s.y1 = cross.y1 - sign * kCrossHalf;
    s.x2 = cross.x1 + kCrossHalf;
    s.y2 = cross.y1 + sign * kCrossHalf;
    s.size = cross.size;
    s.colour = cross.colour;
  }
  strokes[1].title = cross.title;
  return strokes;
}

}  // namespace clothcmp::plot_shapes
