#pragma once
// Plots of series of points against linear or log axes, with grid, ticks, a legend and
// tooltips: the comparison report's plots against time, the sweep's work-precision plot and
// the max-step plot. A plot is laid out once, as a list of shapes, and that list is written
// as SVG or (a figure-style plot) drawn into an RGB image, so the SVG and the PNG agree.
#include <filesystem>
#include <string>
#include <vector>

#include "compare/draw/image.h"
#include "compare/draw/palette.h"

namespace clothcmp {

enum class AxisScale {
  linear,  // ticks at a "nice" step (1, 2 or 5 x 10^n), labels with the decimals it needs
  log,     // ticks at the decades covering the data, labels %g; values <= 0 are not shown
};

struct PlotAxis {
  std::string label;  // quantity and unit
  AxisScale scale = AxisScale::linear;
  // Linear only: the axis runs from min(0, smallest value) to the largest value rather than
  // between ticks (time, from the start to the last frame).
  bool spans_data = false;
};

struct PlotPoint {
  double x = 0.0;
  double y = 0.0;
  // Marks only: a failed point has no y; it is crossed along the top edge at its x, with
  // its tooltip followed by ": failed". So is a point whose y the axis cannot show.
  bool failed = false;
  bool ringed = false;  // marks only: ringed, its tooltip followed by the plot's ring_meaning
  std::string tooltip;  // marks only
};

enum class SeriesDrawing {
  // A line through the points, broken where a point is not shown; a lone point is a dot.
  // The series' name is its tooltip.
  trace,
  // A dot at each point, the dots joined in order (across failed points).
  marks,
};

struct PlotSeries {
  std::string name;  // in the legend
  render::Rgb colour{};
  SeriesDrawing drawing = SeriesDrawing::trace;
  bool dashed = false;
  // The run stopped early: the legend says so, and a trace ends in a cross.
  bool failed = false;
  std::vector<PlotPoint> points;
};

enum class PlotStyle {
  // Inside a page with report_style(), whose CSS classes colour the frame and the text:
  // 560 px wide, boxed, the legend above (as many rows as it needs), the y label vertical,
  // "no data" when there is nothing to plot.
  page,
  // Self-contained, every colour and font an attribute, and the only style plot_image
  // draws: 900 x 560 px, axis lines, the legend on the right.
  figure,
};

struct Plot {
  std::string title;
  PlotAxis x;
  PlotAxis y;
  std::vector<PlotSeries> series;
  PlotStyle style = PlotStyle::page;
  std::string ring_meaning = "Pareto front";  // what a ringed point is
  // Legend entries after the series' for the ring ("ring_meaning") and the failed cross.
  bool marks_legend = false;
};

// An inline <svg> element (no script, no external resource). Deterministic.
std::string plot_svg(const Plot& plot);

inline constexpr const char* kPlotFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

// A figure-style plot as an RGB image, its labels drawn with FreeType from `font`. Throws
// std::invalid_argument for a page-style plot, std::runtime_error when the font cannot be
// loaded.
render::Image plot_image(const Plot& plot, const std::filesystem::path& font = kPlotFont);

}  // namespace clothcmp
