#include "compare/draw/work_precision_plot.h"

namespace clothcmp {
namespace {

// The figure-style plot (compare/draw/plot.h) that draws it: log-log, one series of marks
// per curve in the families' colours, a failed point crossed along the top edge.
Plot figure_of(const WorkPrecisionPlot& wp) {
  Plot plot;
  plot.title = wp.title;
  plot.x = {wp.x_label, AxisScale::log};
  plot.y = {wp.y_label, AxisScale::log};
  plot.style = PlotStyle::figure;
  plot.ring_meaning = "Pareto front";
  plot.marks_legend = wp.marker_legend;
  for (std::size_t c = 0; c < wp.curves.size(); ++c) {
    PlotSeries& series = plot.series.emplace_back();
    series.name = wp.curves[c].name;
    series.colour = palette_colour(Palette::families, c);
    series.drawing = SeriesDrawing::marks;
    series.dashed = wp.curves[c].dashed;
    for (const WorkPrecisionPoint& p : wp.curves[c].points) {
      series.points.push_back({p.cost, p.error * wp.y_scale, p.failed, p.pareto, p.label});
    }
  }
  return plot;
}

}  // namespace

std::string work_precision_svg(const WorkPrecisionPlot& plot) { return plot_svg(figure_of(plot)); }

render::Image work_precision_image(const WorkPrecisionPlot& plot,
                                   const std::filesystem::path& font) {
  return plot_image(figure_of(plot), font);
}

}  // namespace clothcmp
