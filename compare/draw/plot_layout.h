#pragma once
// The shapes a plot (compare/draw/plot.h) is drawn with: its layout, which plot.cpp writes
// as SVG or draws into an image. Internal to the plot module.
#include <array>
#include <string>
#include <vector>

#include "compare/draw/palette.h"
#include "compare/draw/plot.h"

namespace clothcmp::plot_shapes {

// What a shape is part of: in the page style, the CSS class of report_style() that gives
// its colour and font.
enum class Role { none, title, grid, tick, frame, label, legend };

const char* css_class(Role role);  // "" for none

enum class Anchor { start, middle, end };

// Half the width of a cross, px.
inline constexpr double kCrossHalf = 4.0;

// A stroke's dashes, px on then off; solid when `on` is 0.
using Dash = std::array<double, 2>;
inline constexpr Dash kSolid{0, 0};
inline constexpr Dash kSeriesDash{6, 4};  // a PlotSeries with `dashed`

// One thing drawn.
struct Shape {
  // shade: a filled rect; area: a filled polygon through `points`.
  enum Kind { line, polyline, disc, ring, cross, rect, text, shade, area } kind = line;
  Role role = Role::none;
  // line: from (x1, y1) to (x2, y2); disc, ring, cross: centre (x1, y1); rect, shade:
  // corner (x1, y1), width x2, height y2; text: where it is anchored, on its baseline.
  double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
  std::vector<std::array<double, 2>> points;  // polyline, area
  double size = 1;     // line width, radius or font size (px; the page style's CSS sets its own)
  double opacity = 1;  // polyline, area
  render::Rgb colour = kInk;
  Dash dash = kSolid;
  Anchor anchor = Anchor::start;
  bool vertical = false;  // text turned a quarter anticlockwise
  std::string content;    // text
  std::string title;      // tooltip
};

// A plot's size and its shapes, in drawing order.
struct Layout {
  double width = 0;
  double height = 0;
  std::vector<Shape> shapes;

  void add_text(double x, double y, std::string content, Role role, double size,
                Anchor anchor = Anchor::start);
  Shape& add_line(double ax, double ay, double bx, double by, double width, render::Rgb colour,
                  Role role = Role::none, Dash dash = kSolid);
  // A disc, ring, cross or rect at (x, y).
  Shape& add_shape(Shape::Kind kind, double x, double y, double size, render::Rgb colour,
                   std::string title);
};

// The plot's shapes, laid out in its style (compare/draw/plot.h).
Layout layout_plot(const Plot& plot);

// A cross as its two strokes, the second carrying the tooltip.
std::array<Shape, 2> cross_strokes(const Shape& cross);

}  // namespace clothcmp::plot_shapes
