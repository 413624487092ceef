#pragma once
// One figure's time series against its baseline in a tube, like the tube of the
// Modelica / ITI csv-compare tool: the current curve passes when every sample lies in a
// band around the baseline widened in value and in time, so an event (a contact, a
// release) shifted by less than the time tolerance fails only near the shift, not at
// every later sample. A pure function of the two series.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace clothcmp {

struct TubeTolerance {
  double absolute = 0.0;  // in the figure's unit
  double relative = 0.0;  // times the baseline's scale = max |value| over its finite samples
  double time = 0.0;      // s: the baseline may be shifted by up to this much
};

// times in s, strictly increasing and finite; values[i] at times[i], any value (NaN for
// a figure that is undefined at that time, e.g. a penetration without collider).
struct Series {
  std::vector<double> times;
  std::vector<double> values;
};

struct TubeResult {
  bool pass = true;
  std::size_t samples_outside = 0;  // current samples outside (not counting a missing end)
  // The first current sample outside (only meaningful when !pass; when every sample is
  // inside but the run is too short, first_index = current.times.size() and these describe
  // the baseline's end, with got = NaN).
  std::size_t first_index = 0;
  double first_time = 0.0;  // s
  double expected = 0.0;    // baseline (piecewise linear) at first_time (NaN if none there)
  double got = 0.0;
  double lower = 0.0, upper = 0.0;  // the band at first_time (NaN if none there)
  // Max over samples of (distance outside the band) / value_tolerance; +inf when the
  // tolerance is 0 and a sample is outside, when a sample is outside for another reason
  // (not finite, no baseline there) and when the run is too short or empty.
  double worst_excess = 0.0;
  double value_tolerance = 0.0;  // absolute + relative * scale
  // The current sample farthest outside the band (the first of equals): its index, time and
  // how far outside the band it lies, in the figure's unit (+inf when it is outside for
  // another reason than its value: not finite, no baseline there). Index
  // current.times.size() and distance 0 when no sample is outside (a run only too short).
  std::size_t worst_index = 0;
  double worst_time = 0.0;      // s
  double worst_distance = 0.0;  // beyond lower or upper
  // "" on pass; else one of "outside the band", "not finite", "finite where the baseline
  // is not", "no baseline sample within 0.033 s of t = 3.1 s", "run ends at t = 1.2 s,
  // baseline at 3 s", "run starts at t = 0.5 s, baseline at 0 s", "no samples, baseline
  // has 90", "baseline has no samples, run has 90". A run that is too short at either end says so
  // even when samples are also outside (the first_* fields still name the first of those).
  std::string reason;
};

// The band at time t: the min and the max of the baseline's piecewise-linear curve over
// [t - tol.time, t + tol.time] clipped to the baseline's time range (the curve at the two
// window ends and every baseline sample inside), minus and plus value_tolerance; only
// finite points count. With tol.time = 0 this is interpolation +- value_tolerance. A
// non-finite current value passes only where the window holds the same non-finite value
// (NaN, +inf or -inf) in the baseline. Both series empty pass; one empty fails.
// Times closer than 1e-9 s * (1 + |t|) count as equal, so that sample times computed two
// ways (frame * dt, or a running sum) do not fail at the ends.
// Throws std::invalid_argument when a series' times and values differ in length, its
// times are not finite and strictly increasing, or a tolerance is negative or NaN.
// O(n * samples per window).
TubeResult compare_in_tube(const Series& baseline, const Series& current, const TubeTolerance& tol);

// The lowest and highest finite values of the baseline's curve in compare_in_tube's window
// around t (half-width `time`, s), before value_tolerance widens them: what a plot of the
// band draws. nullopt where no baseline lies within the window or nothing there is finite.
struct TubeRange {
  double min = 0.0, max = 0.0;
};
std::optional<TubeRange> tube_range(const Series& baseline, double t, double time);

}  // namespace clothcmp
