#pragma once
// The work-precision plot of `clothcmp sweep`: log error against log cost, one curve per
// family, the Pareto front marked, failed runs as crosses along the top. A figure-style
// plot of compare/draw/plot.h, so its SVG for the page and its PNG show the same thing.
#include <filesystem>
#include <string>
#include <vector>

#include "compare/draw/image.h"
#include "compare/draw/plot.h"

namespace clothcmp {

struct WorkPrecisionPoint {
  double cost = 0.0;   // x, > 0
  double error = 0.0;  // y, > 0 unless failed
  bool failed = false;
  bool pareto = false;
  std::string label;  // the tooltip in the SVG
};

struct WorkPrecisionCurve {
  std::string name;
  bool dashed = false;                     // Bullet's curves are dashed
  std::vector<WorkPrecisionPoint> points;  // in ladder order
};

struct WorkPrecisionPlot {
  std::string title;
  std::string x_label;   // "wall s per simulated s"
  std::string y_label;   // "error (mm)"
  double y_scale = 1e3;  // shown value = y_scale x error (m -> mm)
  std::vector<WorkPrecisionCurve> curves;
  bool marker_legend = true;  // the legend's "Pareto front" and "failed" entries
};

// An inline <svg> element (no script, no external resource).
std::string work_precision_svg(const WorkPrecisionPlot& plot);

// The same plot as an RGB image (labels with FreeType from `font`). Throws
// std::runtime_error when the font cannot be loaded.
render::Image work_precision_image(const WorkPrecisionPlot& plot,
                                   const std::filesystem::path& font = kPlotFont);

}  // namespace clothcmp
