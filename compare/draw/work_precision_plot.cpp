#include "compare/draw/work_precision_plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "compare/draw/font.h"
#include "compare/draw/html.h"

namespace clothcmp {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

constexpr int kWidth = 900;
constexpr int kHeight = 560;
constexpr double kLeft = 80, kRight = 250, kTop = 50, kBottom = 60;
constexpr Rgb kInk{40, 40, 40};
constexpr Rgb kGrid{220, 220, 220};
constexpr Rgb kFailed{200, 30, 30};

// Colour-blind-safe palette (Okabe-Ito), then greys.
constexpr std::array<Rgb, 8> kPalette = {{{0, 114, 178},
                                          {213, 94, 0},
                                          {0, 158, 115},
                                          {204, 121, 167},
                                          {230, 159, 0},
                                          {86, 180, 233},
                                          {120, 80, 40},
                                          {100, 100, 100}}};

// One thing drawn; the SVG and the raster read the same list.
struct Shape {
  enum Kind { line, disc, ring, text } kind = line;
  double x1 = 0, y1 = 0, x2 = 0, y2 = 0;  // px; a disc or ring: centre in x1, y1
  double size = 1;                        // line width, radius, or font size
  Rgb colour = kInk;
  bool dashed = false;
  int anchor = 0;  // text: 0 start, 1 middle, 2 end
  std::string content;
  std::string title;  // SVG tooltip
};

std::string hex(const Rgb& c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c[0], c[1], c[2]);
  return text;
}

std::string tick_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

// Decades covering [lo, hi] (finite, > 0).
std::array<double, 2> decades(double lo, double hi) {
  if (!(lo > 0) || !std::isfinite(lo) || !(hi > 0) || !std::isfinite(hi)) return {0, 1};
  double a = std::floor(std::log10(lo)), b = std::ceil(std::log10(hi));
  if (b <= a) b = a + 1;
  return {a, b};
}

std::vector<Shape> layout(const WorkPrecisionPlot& plot) {
  double cost_lo = std::numeric_limits<double>::infinity(), cost_hi = 0;
  double err_lo = std::numeric_limits<double>::infinity(), err_hi = 0;
  for (const WorkPrecisionCurve& curve : plot.curves) {
    for (const WorkPrecisionPoint& p : curve.points) {
      if (p.cost > 0 && std::isfinite(p.cost)) {
        cost_lo = std::min(cost_lo, p.cost);
        cost_hi = std::max(cost_hi, p.cost);
      }
      const double e = p.error * plot.y_scale;
      if (!p.failed && e > 0 && std::isfinite(e)) {
        err_lo = std::min(err_lo, e);
        err_hi = std::max(err_hi, e);
      }
    }
  }
  const std::array<double, 2> xd = decades(cost_lo, cost_hi);
  const std::array<double, 2> yd = decades(err_lo, err_hi);
  const double x0 = kLeft, x1 = kWidth - kRight, y0 = kHeight - kBottom, y1 = kTop;
  const auto px = [&](double cost) {
    return x0 + (std::log10(cost) - xd[0]) / (xd[1] - xd[0]) * (x1 - x0);
  };
  const auto py = [&](double shown) {
    return y0 - (std::log10(shown) - yd[0]) / (yd[1] - yd[0]) * (y0 - y1);
  };

  std::vector<Shape> shapes;
  const auto add_text = [&](double x, double y, std::string content, double size, int anchor) {
    Shape s;
    s.kind = Shape::text;
    s.x1 = x;
    s.y1 = y;
    s.size = size;
    s.anchor = anchor;
    s.content = std::move(content);
    shapes.push_back(std::move(s));
  };
  const auto add_line = [&](double ax, double ay, double bx, double by, double width, Rgb colour,
                            bool dashed = false) {
    Shape s;
    s.x1 = ax;
    s.y1 = ay;
    s.x2 = bx;
    s.y2 = by;
    s.size = width;
    s.colour = colour;
    s.dashed = dashed;
    shapes.push_back(std::move(s));
  };

  add_text(x0, 28, plot.title, 16, 0);
  for (int d = static_cast<int>(xd[0]); d <= static_cast<int>(xd[1]); ++d) {
    const double x = px(std::pow(10.0, d));
    add_line(x, y1, x, y0, 1, kGrid);
    add_text(x, y0 + 18, tick_text(std::pow(10.0, d)), 12, 1);
  }
  for (int d = static_cast<int>(yd[0]); d <= static_cast<int>(yd[1]); ++d) {
    const double y = py(std::pow(10.0, d));
    add_line(x0, y, x1, y, 1, kGrid);
    add_text(x0 - 6, y + 4, tick_text(std::pow(10.0, d)), 12, 2);
  }
  add_line(x0, y0, x1, y0, 1.2, kInk);
  add_line(x0, y0, x0, y1, 1.2, kInk);
  add_text((x0 + x1) / 2, y0 + 42, plot.x_label, 13, 1);
  add_text(x0 - 70, y1 - 10, plot.y_label, 13, 0);

  // Failed runs: crosses just above the top of the axes, at their cost.
  const double failed_y = y1 - 4;
  std::vector<Shape> front;
  for (std::size_t c = 0; c < plot.curves.size(); ++c) {
    const WorkPrecisionCurve& curve = plot.curves[c];
    const Rgb colour = kPalette[c % kPalette.size()];
    double last_x = std::numeric_limits<double>::quiet_NaN(), last_y = last_x;
    for (const WorkPrecisionPoint& p : curve.points) {
      if (!(p.cost > 0) || !std::isfinite(p.cost)) continue;
      const double x = px(p.cost);
      const double shown = p.error * plot.y_scale;
      if (p.failed || !(shown > 0) || !std::isfinite(shown)) {
        add_line(x - 4, failed_y - 4, x + 4, failed_y + 4, 1.6, kFailed);
        add_line(x - 4, failed_y + 4, x + 4, failed_y - 4, 1.6, kFailed);
        shapes.back().title = p.label + ": failed";
        continue;
      }
      const double y = py(shown);
      if (std::isfinite(last_x)) add_line(last_x, last_y, x, y, 1.8, colour, curve.dashed);
      Shape dot;
      dot.kind = Shape::disc;
      dot.x1 = x;
      dot.y1 = y;
      dot.size = 3.5;
      dot.colour = colour;
      dot.title = p.label;
      shapes.push_back(dot);
      if (p.pareto) {
        Shape ring = dot;
        ring.kind = Shape::ring;
        ring.size = 7;
        ring.colour = kInk;
        ring.title = p.label + " (Pareto front)";
        front.push_back(ring);
      }
      last_x = x;
      last_y = y;
    }
  }
  shapes.insert(shapes.end(), front.begin(), front.end());

  // Legend on the right.
  double ly = kTop + 10;
  const double lx = x1 + 20;
  for (std::size_t c = 0; c < plot.curves.size(); ++c) {
    const Rgb colour = kPalette[c % kPalette.size()];
    add_line(lx, ly, lx + 24, ly, 2, colour, plot.curves[c].dashed);
    add_text(lx + 30, ly + 4, plot.curves[c].name, 12, 0);
    ly += 20;
  }
  if (!plot.marker_legend) return shapes;
  ly += 6;
  Shape ring;
  ring.kind = Shape::ring;
  ring.x1 = lx + 12;
  ring.y1 = ly;
  ring.size = 7;
  shapes.push_back(ring);
  add_text(lx + 30, ly + 4, "Pareto front", 12, 0);
  ly += 20;
  add_line(lx + 8, ly - 4, lx + 16, ly + 4, 1.6, kFailed);
  add_line(lx + 8, ly + 4, lx + 16, ly - 4, 1.6, kFailed);
  add_text(lx + 30, ly + 4, "failed (top edge)", 12, 0);
  return shapes;
}

// ---- Raster ----

void blend(render::Image& image, int x, int y, const Rgb& colour, double coverage) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height || coverage <= 0) return;
  coverage = std::min(coverage, 1.0);
  std::uint8_t* p = image.pixel(x, y);
  for (int k = 0; k < 3; ++k) {
    p[k] = static_cast<std::uint8_t>(std::lround(p[k] * (1 - coverage) + colour[k] * coverage));
  }
}

void raster_line(render::Image& image, const Shape& s) {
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
      if (s.dashed && std::fmod(t * length, 10.0) > 6.0) continue;
      const double d = std::hypot(cx - (s.x1 + t * dx), cy - (s.y1 + t * dy));
      blend(image, x, y, s.colour, half + 0.5 - d);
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

}  // namespace

std::string work_precision_svg(const WorkPrecisionPlot& plot) {
  char head[200];
  std::snprintf(head, sizeof head,
                "<svg class=\"plot\" viewBox=\"0 0 %d %d\" width=\"%d\" height=\"%d\" "
                "role=\"img\" xmlns=\"http://www.w3.org/2000/svg\">\n",
                kWidth, kHeight, kWidth, kHeight);
  std::string svg = head;
  svg += "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  char buffer[512];
  for (const Shape& s : layout(plot)) {
    const std::string title = s.title.empty() ? "" : "<title>" + html_escape(s.title) + "</title>";
    switch (s.kind) {
      case Shape::line:
        std::snprintf(buffer, sizeof buffer,
                      "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                      "stroke-width=\"%.1f\"%s>",
                      s.x1, s.y1, s.x2, s.y2, hex(s.colour).c_str(), s.size,
                      s.dashed ? " stroke-dasharray=\"6 4\"" : "");
        svg += buffer + title + "</line>\n";
        break;
      case Shape::disc:
      case Shape::ring:
        std::snprintf(
            buffer, sizeof buffer, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" %s>", s.x1, s.y1,
            s.size,
            s.kind == Shape::disc
                ? ("fill=\"" + hex(s.colour) + "\"").c_str()
                : ("fill=\"none\" stroke=\"" + hex(s.colour) + "\" stroke-width=\"1.5\"").c_str());
        svg += buffer + title + "</circle>\n";
        break;
      case Shape::text:
        std::snprintf(buffer, sizeof buffer,
                      "<text x=\"%.1f\" y=\"%.1f\" font-family=\"DejaVu Sans, sans-serif\" "
                      "font-size=\"%.0f\" fill=\"%s\" text-anchor=\"%s\">",
                      s.x1, s.y1, s.size, hex(s.colour).c_str(),
                      s.anchor == 0   ? "start"
                      : s.anchor == 1 ? "middle"
                                      : "end");
        svg += buffer + html_escape(s.content) + "</text>\n";
        break;
    }
  }
  svg += "</svg>\n";
  return svg;
}

render::Image work_precision_image(const WorkPrecisionPlot& plot,
                                   const std::filesystem::path& font_path) {
  render::Image image(kWidth, kHeight);
  std::fill(image.rgb.begin(), image.rgb.end(), std::uint8_t{255});
  render::Font font(font_path);
  for (const Shape& s : layout(plot)) {
    switch (s.kind) {
      case Shape::line:
        raster_line(image, s);
        break;
      case Shape::disc:
      case Shape::ring:
        raster_round(image, s);
        break;
      case Shape::text: {
        const int size = static_cast<int>(s.size);
        const int width = font.draw(nullptr, 0, 0, s.content, size, s.colour);
        const int x = static_cast<int>(std::lround(s.x1)) - (s.anchor == 1   ? width / 2
                                                             : s.anchor == 2 ? width
                                                                             : 0);
        font.draw(&image, x, static_cast<int>(std::lround(s.y1)), s.content, size, s.colour);
        break;
      }
    }
  }
  return image;
}

}  // namespace clothcmp
