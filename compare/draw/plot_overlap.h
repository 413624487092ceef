#pragma once
// Which traces of a plot (compare/draw/plot.h) would hide under a later one. The rule,
// deterministic and in px so it matches what is seen: a trace lies over an earlier trace
// when at least kOverlapShare of its placed points are within kOverlapPx vertically of the
// earlier trace at the same x (read along its lines; outside them, or across their gaps, a
// point does not count). A trace drawn later covers an earlier one, so the later one is the
// one dashed, each level of lying over another dashed differently, and its legend entry
// names the traces under it. Internal to the plot module.
#include <array>
#include <cstddef>
#include <vector>

#include "compare/draw/plot.h"
#include "compare/draw/plot_axis.h"
#include "compare/draw/plot_layout.h"

namespace clothcmp::plot_shapes {

inline constexpr double kOverlapPx = 1.0;
inline constexpr double kOverlapShare = 0.9;

struct Overlap {
  std::vector<std::size_t> under;  // the earlier traces it lies over, in order
  int depth = 0;                   // 0 over none, else 1 + the deepest trace under it
};

// One per series of the plot (marks lie over nothing). Only the axes' lengths in px matter,
// not where they start.
std::vector<Overlap> trace_overlaps(const Plot& plot, const Axis& x, const Axis& y);

// The dash (px on, off) of a trace at `depth` (> 0): a different one per level.
Dash overlap_dash(int depth);

}  // namespace clothcmp::plot_shapes
