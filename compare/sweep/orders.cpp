#include "compare/sweep/orders.h"

#include <algorithm>
#include <cmath>

#include "compare/sweep/result.h"
#include "compare/verdict/observed_order.h"
#include "core/text.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Whether `out` (its order and rung orders found) converges by the rule, and why.
void judge_order(MeasureOrder& out, int expected) {
  const double p = out.order;
  if (at_expected_order(p, expected)) {
    out.converges = true;
    out.why = format_text("order %.2f within %g of the expected %d", p, kOrderTolerance, expected);
  } else if (out.rungs >= kConsistentRungs && p >= kPositiveOrder && out.lowest > 0) {
    out.converges = true;
    out.why = format_text(
        "order %.2f, not the expected %d, but >= %g and the error falls at every "
        "rung (rung orders %.2f to %.2f)",
        p, expected, kPositiveOrder, out.lowest, out.highest);
  } else {
    out.why = format_text(
        "order %.2f (rung orders %.2f to %.2f over %d rungs): not within %g of the "
        "expected %d, nor >= %g with the error falling at each of >= %d rungs",
        p, out.lowest, out.highest, out.rungs, kOrderTolerance, expected, kPositiveOrder,
        kConsistentRungs);
  }
}

}  // namespace

MeasureOrder observed_order(std::span<const int> steps, std::span<const double> errors,
                            int expected) {
  MeasureOrder out;
  std::vector<double> x, y;  // ln dt (up to a constant: -ln steps), ln error
  for (std::size_t i = 0; i < std::min(steps.size(), errors.size()); ++i) {
    if (!(std::isfinite(errors[i]) && errors[i] > 0) || steps[i] <= 0) continue;
    x.push_back(-std::log(static_cast<double>(steps[i])));
    y.push_back(std::log(errors[i]));
  }
  out.rungs = static_cast<int>(x.size());
  if (out.rungs < 2) {
    out.why = format_text("%d rung%s with a finite positive error: no order", out.rungs,
                          out.rungs == 1 ? "" : "s");
    return out;
  }
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(y.size());
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  out.order = sxx > 0 ? sxy / sxx : kNaN;
  for (std::size_t i = 1; i < x.size(); ++i) {
    const double q = observed_order(y[i - 1] - y[i], x[i - 1] - x[i]);
    if (!(out.lowest <= q)) out.lowest = q;
    if (!(out.highest >= q)) out.highest = q;
  }
  judge_order(out, expected);
  return out;
}

std::vector<FamilyOrders> family_orders(const SweepResult& result) {
  std::vector<FamilyOrders> orders;
  for (std::size_t f = 0; f < result.families.size(); ++f) {
    FamilyOrders fo;
    fo.family = static_cast<int>(f);
    fo.expected_order = result.families[f].expected_order;
    std::vector<const SweepPoint*> rungs;
    for (const SweepPoint& p : result.points) {
      if (p.family == fo.family) rungs.push_back(&p);
    }
    std::sort(rungs.begin(), rungs.end(),
              [](const SweepPoint* a, const SweepPoint* b) { return a->steps < b->steps; });
    std::vector<int> steps;
    for (const SweepPoint* p : rungs) steps.push_back(p->steps);
    for (ErrorMeasure m : kAllMeasures) {
      std::vector<double> errors;
      for (const SweepPoint* p : rungs) errors.push_back(p->failed ? kNaN : p->errors.value(m));
      fo.measures[static_cast<std::size_t>(m)] = observed_order(steps, errors, fo.expected_order);
    }
    orders.push_back(std::move(fo));
  }
  return orders;
}

}  // namespace clothcmp
