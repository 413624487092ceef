#include "compare/draw/plot_axis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include "core/text.h"

namespace clothcmp::plot_shapes {
namespace {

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

// Whether an automatic axis is log: no value below 0, and the positive ones spanning more
// than kAutomaticLogSpan.
bool wants_log(const AxisData& data) {
  return !data.values.empty() && data.values.lo >= 0 && !data.positive.empty() &&
         data.positive.hi > kAutomaticLogSpan * data.positive.lo;
}

// "10" and the exponent in superscript digits (UTF-8), e.g. 10⁻³.
std::string power_of_ten(int exponent) {
  static constexpr std::array<const char*, 10> kDigits = {"⁰", "¹", "²", "³", "⁴",
                                                          "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string digits;
  for (const char c : std::to_string(std::abs(exponent))) digits += kDigits[c - '0'];
  return "10" + std::string(exponent < 0 ? "⁻" : "") + digits;
}

}  // namespace

double Axis::to_px(double v) const {
  const double length = end - start;
  if (scale == AxisScale::linear) {
    return vertical ? start + (hi - v) / (hi - lo) * length : start + (v - lo) / (hi - lo) * length;
  }
  const double exponent = v > 0 ? std::max(std::log10(v), lo) : lo;
  const double along = (exponent - lo) / (hi - lo) * length;
  return vertical ? end - along : start + along;
}

bool Axis::clips(double v) const {
  return automatic && scale == AxisScale::log && std::isfinite(v) && !(v >= std::pow(10.0, lo));
}

std::vector<double> Axis::ticks() const {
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

std::string Axis::label(double v) const {
  if (scale == AxisScale::log) {
    if (automatic) return power_of_ten(static_cast<int>(std::lround(std::log10(v))));
    return format_text("%g", v);
  }
  const double magnitude = std::max(std::abs(lo), std::abs(hi));
  if (step < 1e-4 || magnitude >= 1e6) return format_text("%.3g", v);
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
  return format_text("%.*f", decimals, v);
}

std::string Axis::note(bool clipped, bool zero) const {
  if (!clipped) return "log scale";
  return "log scale: values below " + power_of_ten(static_cast<int>(lo)) +
         (zero ? " (and 0)" : "") + " are drawn on the bottom edge";
}

bool shows(const PlotAxis& axis, double v) {
  return std::isfinite(v) && (axis.scale != AxisScale::log || v > 0);
}

bool placed(const Plot& plot, const PlotPoint& p) {
  return !p.failed && shows(plot.x, p.x) && shows(plot.y, p.y);
}

Axis make_axis(const PlotAxis& plot_axis, const AxisData& data, double start, double end,
               bool vertical) {
  Axis axis;
  axis.scale = plot_axis.scale == AxisScale::automatic
                   ? (wants_log(data) ? AxisScale::log : AxisScale::linear)
                   : plot_axis.scale;
  axis.automatic = plot_axis.scale == AxisScale::automatic;
  axis.start = start;
  axis.end = end;
  axis.vertical = vertical;
  if (axis.scale == AxisScale::log) {
    // The decades covering the data (and the bands' positive limits), or 10^0 to 10^1
    // without any; an automatic axis at most kAutomaticLogDecades of them.
    Range positive = data.positive;
    if (data.bands.hi > 0) positive.add(data.bands.hi);
    if (data.bands.lo > 0 && !axis.automatic) positive.add(data.bands.lo);
    axis.lo = 0.0;
    axis.hi = 1.0;
    if (positive.lo > 0 && std::isfinite(positive.lo) && positive.hi > 0 &&
        std::isfinite(positive.hi)) {
      axis.lo = std::floor(std::log10(positive.lo));
      axis.hi = std::ceil(std::log10(positive.hi));
      if (axis.hi <= axis.lo) axis.hi = axis.lo + 1;
      if (axis.automatic) axis.lo = std::max(axis.lo, axis.hi - kAutomaticLogDecades);
    }
    return axis;
  }
  Range range = data.values;
  range.add(data.bands);
  if (range.empty()) range.lo = range.hi = 0.0;
  if (!plot_axis.spans_data) {
    nice_extent(axis, range.lo, range.hi);
    return axis;
  }
  const double lo = std::min(range.lo, 0.0);
  nice_extent(axis, lo, range.hi);
  axis.lo = lo;
  axis.hi = range.hi > lo ? range.hi : lo + 1.0;
  axis.spans_data = true;
  return axis;
}

}  // namespace clothcmp::plot_shapes
