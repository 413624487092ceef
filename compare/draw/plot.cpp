#include "compare/draw/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "compare/draw/font.h"
#include "compare/draw/html.h"
#include "compare/draw/plot_layout.h"
#include "core/text.h"

namespace clothcmp {
namespace {

using plot_shapes::Anchor;
using plot_shapes::cross_strokes;
using plot_shapes::css_class;
using plot_shapes::kCrossHalf;
using plot_shapes::Layout;
using plot_shapes::layout_plot;
using plot_shapes::Role;
using plot_shapes::Shape;
using render::Rgb;

// ---- SVG -------------------------------------------------------------------------------
// The page style names its frame and text by CSS class and writes stroke widths shortest
// (%g); its lines end without a newline, sharing a row with the text after them, and each
// of its series shapes carries a tooltip. The figure style gives every colour and font as
// an attribute and writes widths with one decimal.

struct SvgStyle {
  bool page = false;

  std::string width(double w) const { return format_text(page ? "%g" : "%.1f", w); }
  std::string tooltip(const std::string& title) const {
    if (!page && title.empty()) return "";
    return "<title>" + html_escape(title) + "</title>";
  }
  std::string css(Role role) const {
    if (!page || role == Role::none) return "";
    return std::string(" class=\"") + css_class(role) + "\"";
  }
  std::string stroke(const Shape& s) const {
    return " stroke=\"" + hex_colour(s.colour) + "\" stroke-width=\"" + width(s.size) + "\"" +
           (s.dash[0] > 0 ? format_text(" stroke-dasharray=\"%g %g\"", s.dash[0], s.dash[1]) : "");
  }
};

std::string svg_line(const SvgStyle& style, const Shape& s) {
  std::string svg =
      "<line" + style.css(s.role) +
      format_text(" x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"", s.x1, s.y1, s.x2, s.y2);
  if (!style.page || s.role == Role::none) svg += style.stroke(s);
  if (style.page && s.title.empty()) return svg + "/>";
  return svg + ">" + style.tooltip(s.title) + "</line>" + (style.page ? "" : "\n");
}

std::string svg_text(const SvgStyle& style, const Shape& s) {
  static constexpr std::array<const char*, 3> kAnchors = {"start", "middle", "end"};
  const char* anchor = kAnchors[static_cast<int>(s.anchor)];
  std::string svg = "<text" + style.css(s.role);
  if (style.page) {
    // Whole px where the page style places text at a constant: the title's baseline and
    // the vertical label's x.
    const char* at = s.vertical              ? " x=\"%.0f\" y=\"%.1f\""
                     : s.role == Role::title ? " x=\"%.1f\" y=\"%.0f\""
                                             : " x=\"%.1f\" y=\"%.1f\"";
    svg += format_text(at, s.x1, s.y1);
    if (s.anchor != Anchor::start) svg += format_text(" text-anchor=\"%s\"", anchor);
  } else {
    svg += format_text(
        " x=\"%.1f\" y=\"%.1f\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"%.0f\" "
        "fill=\"%s\" text-anchor=\"%s\"",
        s.x1, s.y1, s.size, hex_colour(s.colour).c_str(), anchor);
  }
  if (s.vertical) svg += format_text(" transform=\"rotate(-90 %.0f %.1f)\"", s.x1, s.y1);
  return svg + ">" + html_escape(s.content) + "</text>\n";
}

std::string svg_shape(const SvgStyle& style, const Shape& s) {
  switch (s.kind) {
    case Shape::line:
      return svg_line(style, s);
    case Shape::polyline: {
      std::string points;
      for (const auto& [x, y] : s.points) {
        points += (points.empty() ? "" : " ") + format_text("%.1f,%.1f", x, y);
      }
      return "<polyline fill=\"none\"" + style.stroke(s) +
             format_text(" stroke-opacity=\"%g\" points=\"", s.opacity) + points + "\">" +
             style.tooltip(s.title) + "</polyline>\n";
    }
    case Shape::disc:
    case Shape::ring:
      return format_text("<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" ", s.x1, s.y1, s.size) +
             (s.kind == Shape::disc
                  ? "fill=\"" + hex_colour(s.colour) + "\""
                  : "fill=\"none\" stroke=\"" + hex_colour(s.colour) + "\" stroke-width=\"1.5\"") +
             ">" + style.tooltip(s.title) + "</circle>\n";
    case Shape::cross: {
      if (!style.page) {
        const std::array<Shape, 2> strokes = cross_strokes(s);
        return svg_line(style, strokes[0]) + svg_line(style, strokes[1]);
      }
      // kCrossHalf = 4: from the top left corner, 8 px down and across, then up and back.
      return format_text("<path d=\"M%.1f %.1fl8 8m0 -8l-8 8\"", s.x1 - kCrossHalf,
                         s.y1 - kCrossHalf) +
             style.stroke(s) + ">" + style.tooltip(s.title) + "</path>\n";
    }
    case Shape::rect:
      return "<rect" + style.css(s.role) +
             format_text(" x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\"", s.x1, s.y1, s.x2,
                         s.y2) +
             (style.page ? "" : " fill=\"none\"" + style.stroke(s)) + "/>\n";
    case Shape::text:
      return svg_text(style, s);
    case Shape::shade:
      return format_text("<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"%s\">",
                         s.x1, s.y1, s.x2, s.y2, hex_colour(s.colour).c_str()) +
             style.tooltip(s.title) + "</rect>\n";
    case Shape::area: {
      std::string points;
      for (const auto& [x, y] : s.points) {
        points += (points.empty() ? "" : " ") + format_text("%.1f,%.1f", x, y);
      }
      return "<polygon fill=\"" + hex_colour(s.colour) +
             format_text("\" fill-opacity=\"%g\" points=\"", s.opacity) + points + "\">" +
             style.tooltip(s.title) + "</polygon>\n";
    }
  }
  return "";
}

// ---- raster ----------------------------------------------------------------------------

void blend(render::Image& image, int x, int y, const Rgb& colour, double coverage) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height || coverage <= 0) return;
  coverage = std::min(coverage, 1.0);
  std::uint8_t* p = image.pixel(x, y);
  for (int k = 0; k < 3; ++k) {
    p[k] = static_cast<std::uint8_t>(std::lround(p[k] * (1 - coverage) + colour[k] * coverage));
  }
}

// A line `s.size` px wide, anti-aliased, dashed (s.dash) from its start.
void raster_line(render::Image& image, const Shape& s, double opacity = 1.0) {
  const double dx = s.x2 - s.x1, dy = s.y2 - s.y1;
  const double length2 = dx * dx + dy * dy;
  const double half = s.size / 2;
  const int xa = static_cast<int>(std::floor(std::min(s.x1, s.x2) - half - 1));
  const int xb = static_cast<int>(std::ceil(std::max(s.x1, s.x2) + half + 1));
  const int ya = static_cast<int>(std::floor(std::min(s.y1, s.y2) - half - 1));
  const int yb = static_cast<int>(std::ceil(std::max(s.y1, s.y2) + half + 1));
  const double length = std::sqrt(length2);
  for (int y = ya; y <= yb; ++y) {
    for (int x = xa; x <= xb; ++x) {
      const double cx = x + 0.5, cy = y + 0.5;
      double t = length2 > 0 ? ((cx - s.x1) * dx + (cy - s.y1) * dy) / length2 : 0.0;
      t = std::clamp(t, 0.0, 1.0);
      if (s.dash[0] > 0 && std::fmod(t * length, s.dash[0] + s.dash[1]) > s.dash[0]) continue;
      const double d = std::hypot(cx - (s.x1 + t * dx), cy - (s.y1 + t * dy));
      blend(image, x, y, s.colour, (half + 0.5 - d) * opacity);
    }
  }
}

void raster_round(render::Image& image, const Shape& s) {
  const double r = s.size;
  for (int y = static_cast<int>(s.y1 - r - 2); y <= static_cast<int>(s.y1 + r + 2); ++y) {
    for (int x = static_cast<int>(s.x1 - r - 2); x <= static_cast<int>(s.x1 + r + 2); ++x) {
      const double d = std::hypot(x + 0.5 - s.x1, y + 0.5 - s.y1);
      const double coverage = s.kind == Shape::disc ? r + 0.5 - d : 1.5 - std::abs(d - r);
      blend(image, x, y, s.colour, coverage);
    }
  }
}

// A polyline as its segments (each dashed from its own start).
void raster_polyline(render::Image& image, const Shape& s) {
  for (std::size_t i = 1; i < s.points.size(); ++i) {
    Shape segment = s;
    segment.kind = Shape::line;
    segment.x1 = s.points[i - 1][0];
    segment.y1 = s.points[i - 1][1];
    segment.x2 = s.points[i][0];
    segment.y2 = s.points[i][1];
    raster_line(image, segment, s.opacity);
  }
}

// A polygon filled (even-odd) at each pixel whose centre it holds, `opacity` opaque.
void raster_fill(render::Image& image, const std::vector<std::array<double, 2>>& points,
                 const Rgb& colour, double opacity) {
  if (points.size() < 3) return;
  for (int y = 0; y < image.height; ++y) {
    const double cy = y + 0.5;
    std::vector<double> crossings;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto& a = points[i];
      const auto& b = points[(i + 1) % points.size()];
      if ((a[1] <= cy) == (b[1] <= cy)) continue;
      crossings.push_back(a[0] + (cy - a[1]) / (b[1] - a[1]) * (b[0] - a[0]));
    }
    std::sort(crossings.begin(), crossings.end());
    for (std::size_t i = 0; i + 1 < crossings.size(); i += 2) {
      const int from = static_cast<int>(std::ceil(crossings[i] - 0.5));
      const int to = static_cast<int>(std::floor(crossings[i + 1] - 0.5));
      for (int x = from; x <= to; ++x) blend(image, x, y, colour, opacity);
    }
  }
}

void raster_text(render::Image& image, render::Font& font, const Shape& s) {
  const int size = static_cast<int>(s.size);
  const int width = font.draw(nullptr, 0, 0, s.content, size, s.colour);
  const int x = static_cast<int>(std::lround(s.x1)) - (s.anchor == Anchor::middle ? width / 2
                                                       : s.anchor == Anchor::end  ? width
                                                                                  : 0);
  font.draw(&image, x, static_cast<int>(std::lround(s.y1)), s.content, size, s.colour);
}

}  // namespace

std::string plot_svg(const Plot& plot) {
  const Layout layout = layout_plot(plot);
  const SvgStyle style{plot.style == PlotStyle::page};
  std::string svg = format_text(
      "<svg class=\"plot\" viewBox=\"0 0 %.0f %.0f\" width=\"%.0f\" height=\"%.0f\" role=\"img\" ",
      layout.width, layout.height, layout.width, layout.height);
  svg += style.page ? "aria-label=\"" + html_escape(plot.title) + "\">\n"
                    : "xmlns=\"http://www.w3.org/2000/svg\">\n"
                      "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  for (const Shape& s : layout.shapes) svg += svg_shape(style, s);
  svg += "</svg>\n";
  return svg;
}

render::Image plot_image(const Plot& plot, const std::filesystem::path& font_path) {
  if (plot.style != PlotStyle::figure) {
    throw std::invalid_argument("plot_image draws figure-style plots only");
  }
  const Layout layout = layout_plot(plot);
  render::Image image(static_cast<int>(layout.width), static_cast<int>(layout.height));
  std::fill(image.rgb.begin(), image.rgb.end(), std::uint8_t{255});
  render::Font font(font_path);
  for (const Shape& s : layout.shapes) {
    switch (s.kind) {
      case Shape::line:
        raster_line(image, s);
        break;
      case Shape::polyline:
        raster_polyline(image, s);
        break;
      case Shape::disc:
      case Shape::ring:
        raster_round(image, s);
        break;
      case Shape::cross:
        for (const Shape& stroke : cross_strokes(s)) raster_line(image, stroke);
        break;
      case Shape::rect:  // the page style's frame only
        break;
      case Shape::shade:
        raster_fill(
            image,
            {{s.x1, s.y1}, {s.x1 + s.x2, s.y1}, {s.x1 + s.x2, s.y1 + s.y2}, {s.x1, s.y1 + s.y2}},
            s.colour, 1.0);
        break;
      case Shape::area:
        raster_fill(image, s.points, s.colour, s.opacity);
        break;
      case Shape::text:
        raster_text(image, font, s);
        break;
    }
  }
  return image;
}

}  // namespace clothcmp
