#include "compare/draw/plot_layout.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "compare/draw/plot_axis.h"
#include "compare/draw/plot_overlap.h"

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
                        Role role, Dash dash) {
  Shape& s = shapes.emplace_back();
  s.role = role;
  s.x1 = ax;
  s.y1 = ay;
  s.x2 = bx;
  s.y2 = by;
  s.size = width;
  s.colour = colour;
  s.dash = dash;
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

// The plot area, px.
struct Frame {
  double left, right, top, bottom;
};

// Page style: 560 px wide, the plot area 220 px high below the legend rows, a row below
// the x label for the log axis's note.
constexpr double kPageWidth = 560, kPageLeft = 72, kPageRight = 16, kPagePlotHeight = 220,
                 kPageBottom = 46, kPageLegendRow = 18, kPageNoteRow = 16;
// Figure style: 900 x 560 px, the legend in the right margin.
constexpr double kFigureWidth = 900, kFigureHeight = 560, kFigureLeft = 80, kFigureRight = 250,
                 kFigureTop = 50, kFigureBottom = 60;
// Error bands: the series' colour, this opaque.
constexpr double kBandOpacity = 0.2;
// Rows of the shaded ranges' labels along the top of the plot area, px apart.
constexpr double kShadeLabelRow = 14;
constexpr int kShadeLabelRows = 3;

// The series' legend entry: its name, then whether it failed and what it lies over.
std::string legend_name(const Plot& plot, std::size_t index, const Overlap& overlap) {
  const PlotSeries& series = plot.series[index];
  std::string notes = series.failed ? "failed" : "";
  if (!overlap.under.empty()) {
    std::string names;
    for (const std::size_t under : overlap.under) {
      names += (names.empty() ? "" : ", ") + plot.series[under].name;
    }
    notes += (notes.empty() ? "" : "; ") + std::string("over ") + names;
  }
  return notes.empty() ? series.name : series.name + " (" + notes + ")";
}

Dash series_dash(const PlotSeries& series, const Overlap& overlap) {
  if (overlap.depth > 0) return overlap_dash(overlap.depth);
  return series.dashed ? kSeriesDash : kSolid;
}

bool has_band(const PlotPoint& p) { return std::isfinite(p.lower) && std::isfinite(p.upper); }

// Rough width of text in px at the plots' 12 px font, enough to lay out a legend.
double text_width(const std::string& text) { return 6.8 * static_cast<double>(text.size()); }

// Page style: where each legend entry goes (its text's baseline), flowing left to right and
// wrapping at the plot's width.
std::vector<std::array<double, 2>> flow_legend(const std::vector<std::string>& names) {
  std::vector<std::array<double, 2>> spots;
  double cursor = kPageLeft, row_y = 38.0;
  for (const std::string& name : names) {
    const double w = 30.0 + text_width(name);
    if (cursor > kPageLeft && cursor + w > kPageWidth - kPageRight) {
      cursor = kPageLeft;
      row_y += kPageLegendRow;
    }
    spots.push_back({cursor, row_y});
    cursor += w + 12.0;
  }
  return spots;
}

// The values the axes are made from. A trace's points count where both their values are
// shown, with their error bands; marks' values each on its own (a failed point's x, where
// it is crossed, but not its y).
struct PlotData {
  AxisData x, y;
};
PlotData plot_data(const Plot& plot) {
  PlotData data;
  for (const PlotSeries& series : plot.series) {
    const bool marks = series.drawing == SeriesDrawing::marks;
    for (const PlotPoint& p : series.points) {
      if (marks ? shows(plot.x, p.x) : placed(plot, p)) data.x.add_value(p.x);
      if (marks ? !p.failed && shows(plot.y, p.y) : placed(plot, p)) data.y.add_value(p.y);
      if (!marks && placed(plot, p) && has_band(p)) {
        data.y.bands.add(p.lower);
        data.y.bands.add(p.upper);
      }
    }
  }
  return data;
}

// An automatic y axis that chose log: "log scale", and what it puts on its floor.
std::string log_note(const Plot& plot, const Axis& y) {
  if (!y.automatic || y.scale != AxisScale::log) return "";
  bool clipped = false, zero = false;
  for (const PlotSeries& series : plot.series) {
    for (const PlotPoint& p : series.points) {
      if (!placed(plot, p) || !y.clips(p.y)) continue;
      clipped = true;
      zero = zero || p.y <= 0;
    }
  }
  return y.note(clipped, zero);
}

// The shaded x ranges, clipped to the plot area, and their labels along its top: each
// centred on its range (kept inside the area), on the first row where it clears the
// labels before it.
void add_shading(Layout& layout, const Plot& plot, const Frame& f, const Axis& x) {
  struct Label {
    double centre;
    const std::string* text;
  };
  std::vector<Label> labels;
  for (std::size_t i = 0; i < plot.shaded.size(); ++i) {
    const ShadedRange& range = plot.shaded[i];
    const double from = std::clamp(x.to_px(range.from), f.left, f.right);
    const double to = std::clamp(x.to_px(range.to), f.left, f.right);
    if (!(to - from >= 0.5)) continue;  // outside the axis, empty or not finite
    Shape& shade = layout.add_shape(Shape::shade, from, f.top, 1, shade_colour(i), range.label);
    shade.x2 = to - from;
    shade.y2 = f.bottom - f.top;
    labels.push_back({(from + to) / 2, &range.label});
  }
  std::array<double, kShadeLabelRows> row_end;
  row_end.fill(-std::numeric_limits<double>::infinity());
  for (const Label& label : labels) {
    const double half = text_width(*label.text) / 2;
    const double centre = std::max(f.left + 3 + half, std::min(label.centre, f.right - 3 - half));
    int row = 0;
    while (row + 1 < kShadeLabelRows && centre - half < row_end[row] + 4) ++row;
    row_end[row] = centre + half;
    layout.add_text(centre, f.top + 13 + row * kShadeLabelRow, *label.text, Role::tick, 12,
                    Anchor::middle);
  }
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

// A trace's error band: a translucent polygon per run of points with a finite band, from
// its lower limits forward to its upper ones back (a lone point 3 px wide), inside the
// plot area.
void add_error_band(Layout& layout, const Plot& plot, const PlotSeries& series, const Axis& x,
                    const Axis& y, const Frame& f) {
  std::vector<std::array<double, 3>> run;  // px: x, lower, upper
  const auto flush = [&] {
    if (run.empty()) return;
    if (run.size() == 1) {
      const std::array<double, 3> lone = run[0];
      run = {{lone[0] - 1.5, lone[1], lone[2]}, {lone[0] + 1.5, lone[1], lone[2]}};
    }
    Shape& band = layout.add_shape(Shape::area, 0, 0, 1, series.colour, series.name);
    band.opacity = kBandOpacity;
    for (const auto& p : run) band.points.push_back({p[0], p[1]});
    for (auto p = run.rbegin(); p != run.rend(); ++p) band.points.push_back({(*p)[0], (*p)[2]});
    run.clear();
  };
  for (const PlotPoint& p : series.points) {
    if (!placed(plot, p) || !has_band(p)) {
      flush();
      continue;
    }
    const auto inside = [&](double v) { return std::clamp(y.to_px(v), f.top, f.bottom); };
    run.push_back({x.to_px(p.x), inside(p.lower), inside(p.upper)});
  }
  flush();
}

// A trace: a polyline per unbroken stretch of points, a dot for a lone point, and a cross
// at the last point shown if the run failed.
void add_trace(Layout& layout, const Plot& plot, const PlotSeries& series, Dash dash, const Axis& x,
               const Axis& y) {
  std::vector<std::array<double, 2>> stretch;
  const auto flush = [&] {
    if (stretch.size() == 1) {
      layout.add_shape(Shape::disc, stretch[0][0], stretch[0][1], 2.5, series.colour, series.name);
    } else if (stretch.size() > 1) {
      Shape& line = layout.add_line(0, 0, 0, 0, 1.8, series.colour, Role::none, dash);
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
  const Dash dash = series.dashed ? kSeriesDash : kSolid;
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
      layout.add_line(last_x, last_y, px, py, 1.8, series.colour, Role::none, dash);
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
void add_column_legend(Layout& layout, const Plot& plot, const std::vector<std::string>& names,
                       const std::vector<Dash>& dashes, const Frame& f) {
  double ly = f.top + 10;
  const double lx = f.right + 20;
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    layout.add_line(lx, ly, lx + 24, ly, 2, plot.series[i].colour, Role::none, dashes[i]);
    layout.add_text(lx + 30, ly + 4, names[i], Role::legend, 12);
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

// The plot area and the page's size: the page style's area starts below its legend rows.
Frame place_frame(const Plot& plot, const std::vector<std::array<double, 2>>& legend, bool note,
                  Layout& layout) {
  if (plot.style == PlotStyle::figure) {
    layout.width = kFigureWidth;
    layout.height = kFigureHeight;
    return {kFigureLeft, kFigureWidth - kFigureRight, kFigureTop, kFigureHeight - kFigureBottom};
  }
  const double top = (legend.empty() ? 30.0 : legend.back()[1] + 12.0) + 6.0;
  layout.width = kPageWidth;
  layout.height = top + kPagePlotHeight + kPageBottom + (note ? kPageNoteRow : 0.0);
  return {kPageLeft, kPageWidth - kPageRight, top, top + kPagePlotHeight};
}

}  // namespace

Layout layout_plot(const Plot& plot) {
  const bool page = plot.style == PlotStyle::page;
  const PlotData data = plot_data(plot);
  // The axes' extents, and which traces lie over which, need only the plot area's size;
  // the legend, which says what lies over what, then places the area.
  Axis x = make_axis(
      plot.x, data.x, 0,
      page ? kPageWidth - kPageLeft - kPageRight : kFigureWidth - kFigureLeft - kFigureRight,
      false);
  Axis y = make_axis(plot.y, data.y, 0,
                     page ? kPagePlotHeight : kFigureHeight - kFigureTop - kFigureBottom, true);
  const std::vector<Overlap> overlaps = trace_overlaps(plot, x, y);
  std::vector<std::string> names;
  std::vector<Dash> dashes;
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    names.push_back(legend_name(plot, i, overlaps[i]));
    dashes.push_back(series_dash(plot.series[i], overlaps[i]));
  }
  const std::vector<std::array<double, 2>> legend =
      page ? flow_legend(names) : std::vector<std::array<double, 2>>{};
  const std::string note = log_note(plot, y);
  Layout layout;
  const Frame f = place_frame(plot, legend, !note.empty(), layout);
  x.start = f.left;
  x.end = f.right;
  y.start = f.top;
  y.end = f.bottom;

  add_shading(layout, plot, f, x);
  add_axes(layout, plot, f, x, y, !data.y.values.empty());
  if (!note.empty()) {
    // Page: under the x label; figure: above the plot area's right end.
    layout.add_text(page ? (f.left + f.right) / 2 : f.right, page ? f.bottom + 54 : f.top - 8, note,
                    Role::label, 12, page ? Anchor::middle : Anchor::end);
  }
  for (const PlotSeries& series : plot.series) {
    if (series.drawing == SeriesDrawing::trace) add_error_band(layout, plot, series, x, y, f);
  }
  std::vector<Shape> rings;
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    const PlotSeries& series = plot.series[i];
    if (series.drawing == SeriesDrawing::trace) {
      add_trace(layout, plot, series, dashes[i], x, y);
    } else {
      add_marks(layout, rings, plot, series, x, y, f);
    }
  }
  layout.shapes.insert(layout.shapes.end(), rings.begin(), rings.end());

  if (!page) {
    add_column_legend(layout, plot, names, dashes, f);
    return layout;
  }
  for (std::size_t i = 0; i < legend.size(); ++i) {
    const auto [lx, ly] = legend[i];
    layout.add_line(lx, ly - 4.0, lx + 22.0, ly - 4.0, 3, plot.series[i].colour, Role::none,
                    dashes[i]);
    layout.add_text(lx + 28.0, ly, names[i], Role::legend, 12);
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
