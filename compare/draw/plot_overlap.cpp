#include "compare/draw/plot_overlap.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace clothcmp::plot_shapes {
namespace {

using Point = std::array<double, 2>;
// A trace as its unbroken runs of placed points, px.
using Stretches = std::vector<std::vector<Point>>;

Stretches stretches_of(const Plot& plot, const PlotSeries& series, const Axis& x, const Axis& y) {
  Stretches stretches(1);
  for (const PlotPoint& p : series.points) {
    if (!placed(plot, p)) {
      if (!stretches.back().empty()) stretches.emplace_back();
      continue;
    }
    stretches.back().push_back({x.to_px(p.x), y.to_px(p.y)});
  }
  if (stretches.back().empty()) stretches.pop_back();
  return stretches;
}

// The trace's y at px `at` along one of its lines (x increasing along a stretch); a lone
// point counts within half a px of it.
std::optional<double> y_at(const Stretches& trace, double at) {
  for (const std::vector<Point>& s : trace) {
    if (s.size() == 1) {
      if (std::abs(s[0][0] - at) <= 0.5) return s[0][1];
      continue;
    }
    if (at < s.front()[0] || at > s.back()[0]) continue;
    const auto after =
        std::lower_bound(s.begin(), s.end(), at, [](const Point& p, double v) { return p[0] < v; });
    if (after == s.end()) continue;
    if (after == s.begin() || (*after)[0] == at) return (*after)[1];
    const Point& before = *(after - 1);
    if (!(before[0] < (*after)[0])) continue;  // x not increasing: no line to read
    const double t = (at - before[0]) / ((*after)[0] - before[0]);
    return before[1] + t * ((*after)[1] - before[1]);
  }
  return std::nullopt;
}

bool lies_over(const Stretches& upper, const Stretches& lower) {
  std::size_t points = 0, close = 0;
  for (const std::vector<Point>& s : upper) {
    for (const Point& p : s) {
      ++points;
      const std::optional<double> y = y_at(lower, p[0]);
      if (y && std::abs(*y - p[1]) <= kOverlapPx) ++close;
    }
  }
  return points >= 2 && static_cast<double>(close) >= kOverlapShare * static_cast<double>(points);
}

}  // namespace

std::vector<Overlap> trace_overlaps(const Plot& plot, const Axis& x, const Axis& y) {
  std::vector<Stretches> traces;
  for (const PlotSeries& series : plot.series) {
    traces.push_back(series.drawing == SeriesDrawing::trace ? stretches_of(plot, series, x, y)
                                                            : Stretches{});
  }
  std::vector<Overlap> overlaps(plot.series.size());
  for (std::size_t i = 0; i < traces.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (traces[i].empty() || traces[j].empty() || !lies_over(traces[i], traces[j])) continue;
      overlaps[i].under.push_back(j);
      overlaps[i].depth = std::max(overlaps[i].depth, overlaps[j].depth + 1);
    }
  }
  return overlaps;
}

Dash overlap_dash(int depth) {
  // Half on over a solid line; shorter, then longer dashes over a dashed one.
  static constexpr std::array<Dash, 3> kDashes = {{{5, 5}, {2, 4}, {9, 3}}};
  return kDashes[static_cast<std::size_t>(std::max(depth, 1) - 1) % kDashes.size()];
}

}  // namespace clothcmp::plot_shapes
