#pragma once
// The axes of a plot (compare/draw/plot.h): the scale an automatic axis takes, the extent
// its values need, its ticks and their labels, and where a value goes in px. Internal to
// the plot module.
#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "compare/draw/plot.h"

namespace clothcmp::plot_shapes {

// The smallest and largest of the values added; empty (lo > hi) when none was.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void add(const Range& other) {
    lo = std::min(lo, other.lo);
    hi = std::max(hi, other.hi);
  }
  bool empty() const { return !(lo <= hi); }
};

// What one axis is made from: the points' values it shows, and the values of error bands,
// which widen its extent but do not choose its scale.
struct AxisData {
  Range values;
  Range positive;  // the positive ones among `values`
  Range bands;     // finite band limits
  void add_value(double v) {
    values.add(v);
    if (v > 0) positive.add(v);
  }
};

// An axis as drawn: its extent, its ticks and where values go in px.
struct Axis {
  AxisScale scale = AxisScale::linear;  // linear or log: an automatic axis's choice
  bool automatic = false;               // chosen for an automatic axis
  double lo = 0.0;                      // linear: values; log: exponents of ten
  double hi = 1.0;
  double step = 0.2;        // linear: between ticks
  bool spans_data = false;  // linear: hi is the data's end, not a tick
  double start = 0.0;       // px: left, or top of a vertical axis
  double end = 1.0;         // px: right, or bottom
  bool vertical = false;    // values grow upwards

  // A log axis puts a value below its floor (0 among them) on the floor.
  double to_px(double v) const;
  // An automatic log axis: whether `v` lies below its floor, so is drawn on it.
  bool clips(double v) const;
  std::vector<double> ticks() const;
  // Linear: as many decimals as the step needs, or %.3g for extreme scales. Log: %g, or
  // 10 with a superscript exponent on an automatic axis.
  std::string label(double v) const;
  // An automatic log axis: "log scale", and what it puts on its floor when `clipped`
  // (`zero`: some of those values are 0 or less).
  std::string note(bool clipped, bool zero) const;
};

// Whether the axis can show `v` (a log axis only positive values; an automatic one every
// finite value, those below its floor on the floor).
bool shows(const PlotAxis& axis, double v);

// Whether the point is drawn where it is (not a gap, not a cross along the top).
bool placed(const Plot& plot, const PlotPoint& p);

// The axis of `data` from px `start` to `end`.
Axis make_axis(const PlotAxis& plot_axis, const AxisData& data, double start, double end,
               bool vertical);

}  // namespace clothcmp::plot_shapes
