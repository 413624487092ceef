#include "core/tube.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/text.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

void check_series(const Series& series, const char* name) {
  if (series.times.size() != series.values.size()) {
    throw std::invalid_argument(format_text("compare_in_tube: %s has %zu times but %zu values",
                                            name, series.times.size(), series.values.size()));
  }
  for (std::size_t i = 0; i < series.times.size(); ++i) {
    if (!std::isfinite(series.times[i]) || (i > 0 && !(series.times[i] > series.times[i - 1]))) {
      throw std::invalid_argument(format_text(
          "compare_in_tube: %s's times must be finite and strictly increasing (sample %zu)", name,
          i));
    }
  }
}

void check_tolerance(double value, const char* name) {
  if (!(value >= 0.0)) {
    throw std::invalid_argument(
        format_text("compare_in_tube: tolerance %s = %g, expected >= 0", name, value));
  }
}

// Sample times computed two ways (frame * dt, a running sum) differ in the last bits.
double time_slack(double t) { return 1e-9 * (1.0 + std::abs(t)); }

// The baseline's piecewise-linear curve at s, s within its time range. A sample's own time
// gives its own value, so a NaN neighbour does not spoil it.
double curve_at(const Series& baseline, double s) {
  const auto& times = baseline.times;
  const auto it = std::lower_bound(times.begin(), times.end(), s);
  if (it == times.end()) return baseline.values.back();
  const std::size_t k = static_cast<std::size_t>(it - times.begin());
  if (*it == s || k == 0) return baseline.values[k];
  const double t0 = times[k - 1], t1 = times[k];
  const double v0 = baseline.values[k - 1], v1 = baseline.values[k];
  if (v0 == v1) return v0;  // exact on flat stretches (steps), whatever the rounding
  return v0 + (v1 - v0) * ((s - t0) / (t1 - t0));
}

// What the baseline does in the time window around one current sample.
struct Window {
  bool exists = false;  // false: no baseline within tol.time of t
  double expected = kNaN;
  double min = kInf, max = -kInf;  // over the finite points
  bool has_nan = false, has_pos_inf = false, has_neg_inf = false;

  void add(double v) {
    if (std::isnan(v)) {
      has_nan = true;
    } else if (std::isinf(v)) {
      (v > 0 ? has_pos_inf : has_neg_inf) = true;
    } else {
      min = std::min(min, v);
      max = std::max(max, v);
    }
  }
  bool has_finite() const { return min <= max; }
  bool holds_non_finite(double v) const {
    if (std::isnan(v)) return has_nan;
    return v > 0 ? has_pos_inf : has_neg_inf;
  }
};

Window window_at(const Series& baseline, double t, double half_width) {
  Window w;
  const double first = baseline.times.front(), last = baseline.times.back();
  if (t - half_width - time_slack(t) > last || t + half_width + time_slack(t) < first) return w;
  w.exists = true;
  const double lo = std::clamp(t - half_width, first, last);
  const double hi = std::clamp(t + half_width, first, last);
  w.add(curve_at(baseline, lo));
  w.add(curve_at(baseline, hi));
  const auto& times = baseline.times;
  for (auto it = std::upper_bound(times.begin(), times.end(), lo); it != times.end() && *it < hi;
       ++it) {
    w.add(baseline.values[static_cast<std::size_t>(it - times.begin())]);
  }
  w.expected = curve_at(baseline, std::clamp(t, first, last));
  if (t < first - time_slack(first) || t > last + time_slack(last)) w.expected = kNaN;
  return w;
}

// Records the first problem's place in the result.
void describe(TubeResult& result, std::size_t index, double t, double got, const Window& w) {
  result.first_index = index;
  result.first_time = t;
  result.got = got;
  result.expected = w.expected;
  result.lower = w.has_finite() ? w.min - result.value_tolerance : kNaN;
  result.upper = w.has_finite() ? w.max + result.value_tolerance : kNaN;
}

}  // namespace

TubeResult compare_in_tube(const Series& baseline, const Series& current,
                           const TubeTolerance& tol) {
  check_series(baseline, "the baseline");
  check_series(current, "the current series");
  check_tolerance(tol.absolute, "absolute");
  check_tolerance(tol.relative, "relative");
  check_tolerance(tol.time, "time");

  TubeResult result;
  double scale = 0.0;
  for (double v : baseline.values) {
    if (std::isfinite(v)) scale = std::max(scale, std::abs(v));
  }
  result.value_tolerance = tol.absolute + tol.relative * scale;
  const std::size_t n = current.times.size();
  result.worst_index = n;
  if (baseline.times.empty() && n == 0) return result;

  result.pass = false;
  if (baseline.times.empty()) {
    result.samples_outside = n;
    result.worst_excess = kInf;
    result.worst_index = 0;
    result.worst_time = current.times[0];
    result.worst_distance = kInf;
    result.reason = format_text("baseline has no samples, run has %zu", n);
    describe(result, 0, current.times[0], current.values[0], Window{});
    return result;
  }
  const double first = baseline.times.front(), last = baseline.times.back();
  if (n == 0) {
    result.worst_excess = kInf;
    result.reason = format_text("no samples, baseline has %zu", baseline.times.size());
    describe(result, 0, first, kNaN, window_at(baseline, first, tol.time));
    return result;
  }

  bool found = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = current.times[i], v = current.values[i];
    const Window w = window_at(baseline, t, tol.time);
    std::string reason;
    double distance = 0.0;  // outside the band, in the figure's unit
    if (!w.exists) {
      reason = format_text("no baseline sample within %g s of t = %g s", tol.time, t);
      distance = kInf;
    } else if (!std::isfinite(v)) {
      if (!w.holds_non_finite(v)) {
        reason = "not finite";
        distance = kInf;
      }
    } else if (!w.has_finite()) {
      reason = "finite where the baseline is not";
      distance = kInf;
    } else {
      const double lower = w.min - result.value_tolerance;
      const double upper = w.max + result.value_tolerance;
      if (v < lower) {
        reason = "outside the band";
        distance = lower - v;
      } else if (v > upper) {
        reason = "outside the band";
        distance = v - upper;
      }
    }
    if (reason.empty()) continue;
    ++result.samples_outside;
    // Positive / 0 is +inf: any excess over a zero tolerance is infinitely many tolerances.
    const double excess = std::isinf(distance) ? kInf : distance / result.value_tolerance;
    result.worst_excess = std::max(result.worst_excess, excess);
    if (result.worst_index == n || distance > result.worst_distance) {
      result.worst_index = i;
      result.worst_time = t;
      result.worst_distance = distance;
    }
    if (!found) {
      found = true;
      result.reason = reason;
      describe(result, i, t, v, w);
    }
  }

  // A run too short at either end: the missing samples cannot be compared, so it fails
  // even when every sample it has is inside, and that is the first thing to say.
  const double run_first = current.times.front(), run_last = current.times.back();
  std::string short_reason;
  double missing_time = 0.0;
  if (run_last < last - tol.time - time_slack(last)) {
    short_reason = format_text("run ends at t = %g s, baseline at %g s", run_last, last);
    missing_time = last;
  } else if (run_first > first + tol.time + time_slack(first)) {
    short_reason = format_text("run starts at t = %g s, baseline at %g s", run_first, first);
    missing_time = first;
  }
  if (!short_reason.empty()) {
    result.worst_excess = kInf;
    result.reason = short_reason;
    if (!found)
      describe(result, n, missing_time, kNaN, window_at(baseline, missing_time, tol.time));
    return result;
  }
  result.pass = !found;
  return result;
}

std::optional<TubeRange> tube_range(const Series& baseline, double t, double time) {
  if (baseline.times.empty()) return std::nullopt;
  const Window w = window_at(baseline, t, time);
  if (!w.exists || !w.has_finite()) return std::nullopt;
  return TubeRange{w.min, w.max};
}

}  // namespace clothcmp
