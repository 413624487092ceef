#pragma once
// Plots of series of points against linear or log axes, with grid, ticks, a legend and
// tooltips, optional shaded x ranges and error bands: the comparison report's plots
// against time, the sweep's work-precision plot and the max-step plot. A plot is laid out
// once, as a list of shapes, and that list is written as SVG or (a figure-style plot)
// drawn into an RGB image, so the SVG and the PNG agree.
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "compare/draw/image.h"
#include "compare/draw/palette.h"

namespace clothcmp {

enum class AxisScale {
  linear,  // ticks at a "nice" step (1, 2 or 5 x 10^n), labels with the decimals it needs
  log,     // ticks at the decades covering the data, labels %g; values <= 0 are not shown
  // y axes only: log when every value shown is >= 0 and the positive ones span more than
  // kAutomaticLogSpan, linear otherwise. Such a log axis reaches at most
  // kAutomaticLogDecades below its top; a value below its floor (0 among them) is drawn on
  // the bottom edge, and a note under the plot says so. Its ticks are labelled 10 with a
  // superscript exponent.
  automatic,
};

// The ratio of the largest to the smallest positive value above which an automatic axis
// is log (two decades: a curve falling from 300 J to 1 J is flat at the bottom of a linear
// axis).
inline constexpr double kAutomaticLogSpan = 100.0;
// The decades an automatic log axis shows at most: a floor under values that fall towards
// 0 (a run coming to rest), so the rest of the curve keeps its room.
inline constexpr int kAutomaticLogDecades = 6;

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
  // Traces only: the error band at this point, filled translucent from lower to upper
  // along every run of points where both are finite. Part of the y axis's range.
  double lower = NAN;
  double upper = NAN;
};

enum class SeriesDrawing {
  // A line through the points, broken where a point is not shown; a lone point is a dot.
  // The series' name is its tooltip. A trace lying within a pixel of an earlier one over
  // most of its points is drawn dashed over it, and its legend says so (plot_overlap.h).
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

// An x range shaded behind the series, its label along the top of the plot area (e.g. a
// phase of a run: fall, impact, settling, rest).
struct ShadedRange {
  double from = 0.0;
  double to = 0.0;
  std::string label;
};

struct Plot {
  std::string title;
  PlotAxis x;
  PlotAxis y;
  std::vector<PlotSeries> series;
  std::vector<ShadedRange> shaded;  // in order along x, clipped to the x axis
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
