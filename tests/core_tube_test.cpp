// The tube comparison of a time series against its baseline: each edge case of
// core/tube.h, with expectations worked out by hand from the series built here.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "core/tube.h"

namespace clothcmp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDt = 0.01;  // s, one frame

// Samples at k * kDt, k = 0 .. count - 1, of f(t).
template <class F>
Series sampled(std::size_t count, F f) {
  Series s;
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) * kDt;
    s.times.push_back(t);
    s.values.push_back(f(t));
  }
  return s;
}

// A smooth figure with a negative excursion, so its scale is a |minimum|.
Series wave(std::size_t count = 301) {
  return sampled(count, [](double t) { return 2.0 * std::sin(3.0 * t) - 1.5 * t; });
}

// 0 before sample `step`, 1 from it on.
Series step_at(std::size_t step, std::size_t count = 100) {
  Series s = sampled(count, [](double) { return 0.0; });
  for (std::size_t k = step; k < count; ++k) s.values[k] = 1.0;
  return s;
}

TEST(Tube, IdenticalSeriesPassWithZeroTolerance) {
  const Series baseline = wave();
  const TubeResult result = compare_in_tube(baseline, baseline, {});
  EXPECT_TRUE(result.pass);
  EXPECT_EQ(result.samples_outside, 0u);
  EXPECT_EQ(result.worst_excess, 0.0);
  EXPECT_EQ(result.value_tolerance, 0.0);
  EXPECT_EQ(result.reason, "");
}

TEST(Tube, StepShiftedByOneSamplePassesOnlyWithATimeToleranceOfOneSample) {
  const Series baseline = step_at(50);
  const Series late = step_at(51);

  const TubeResult strict = compare_in_tube(baseline, late, {});
  EXPECT_FALSE(strict.pass);
  // Only the sample at which the baseline has stepped and the run not yet differs.
  EXPECT_EQ(strict.samples_outside, 1u);
  EXPECT_EQ(strict.first_index, 50u);
  EXPECT_DOUBLE_EQ(strict.first_time, 50 * kDt);
  EXPECT_EQ(strict.expected, 1.0);
  EXPECT_EQ(strict.got, 0.0);
  EXPECT_EQ(strict.lower, 1.0);
  EXPECT_EQ(strict.upper, 1.0);
  EXPECT_EQ(strict.reason, "outside the band");
  EXPECT_TRUE(std::isinf(strict.worst_excess));  // zero tolerance

  TubeTolerance one_sample;
  one_sample.time = kDt;
  const TubeResult shifted = compare_in_tube(baseline, late, one_sample);
  EXPECT_TRUE(shifted.pass) << shifted.reason;
  // Early by one sample as well: the window is symmetric.
  EXPECT_TRUE(compare_in_tube(baseline, step_at(49), one_sample).pass);
  // Two samples late is more than the window.
  EXPECT_FALSE(compare_in_tube(baseline, step_at(52), one_sample).pass);
}

TEST(Tube, ValueChangeJustAboveTheToleranceFailsJustBelowPasses) {
  const Series baseline = wave();
  double scale = 0.0;  // max |value|, here the negative end of the wave
  for (double v : baseline.values) scale = std::max(scale, std::abs(v));
  ASSERT_GT(scale, 2.0);
  TubeTolerance tol;
  tol.absolute = 0.01;
  tol.relative = 0.02;
  const double band = 0.01 + 0.02 * scale;

  const std::size_t at = 120;
  Series above = baseline;
  above.values[at] += band * (1.0 + 1e-6);
  const TubeResult fail = compare_in_tube(baseline, above, tol);
  EXPECT_FALSE(fail.pass);
  EXPECT_DOUBLE_EQ(fail.value_tolerance, band);
  EXPECT_EQ(fail.samples_outside, 1u);
  EXPECT_EQ(fail.first_index, at);
  EXPECT_DOUBLE_EQ(fail.expected, baseline.values[at]);
  EXPECT_DOUBLE_EQ(fail.upper, baseline.values[at] + band);
  EXPECT_NEAR(fail.worst_excess, 1e-6, 1e-8);

  Series below = baseline;
  below.values[at] -= band * (1.0 - 1e-6);
  EXPECT_TRUE(compare_in_tube(baseline, below, tol).pass);
  below.values[at] = baseline.values[at] - band * (1.0 + 1e-6);
  const TubeResult low = compare_in_tube(baseline, below, tol);
  EXPECT_FALSE(low.pass);
  EXPECT_DOUBLE_EQ(low.lower, baseline.values[at] - band);
}

TEST(Tube, ScaleIgnoresNonFiniteBaselineSamples) {
  Series baseline = sampled(10, [](double) { return 1.0; });
  baseline.values[3] = -4.0;
  baseline.values[5] = kNaN;
  baseline.values[6] = std::numeric_limits<double>::infinity();
  TubeTolerance tol;
  tol.relative = 0.5;
  Series current = baseline;
  const TubeResult result = compare_in_tube(baseline, current, tol);
  EXPECT_TRUE(result.pass) << result.reason;
  EXPECT_DOUBLE_EQ(result.value_tolerance, 0.5 * 4.0);
}

TEST(Tube, BandIsTheCurvesRangeOverTheWindowWithInterpolatedEnds) {
  // A spike of 10 at t = 2 s on a zero line sampled every second.
  Series baseline;
  baseline.times = {0.0, 1.0, 2.0, 3.0, 4.0};
  baseline.values = {0.0, 0.0, 10.0, 0.0, 0.0};
  TubeTolerance tol;
  tol.absolute = 0.5;
  tol.time = 0.5;
  // The baseline's ends (on its zero line), and probes between.
  const auto probes = [](std::vector<double> times, std::vector<double> values) {
    Series s;
    s.times = {0.0};
    s.values = {0.0};
    s.times.insert(s.times.end(), times.begin(), times.end());
    s.values.insert(s.values.end(), values.begin(), values.end());
    s.times.push_back(4.0);
    s.values.push_back(0.0);
    return s;
  };
  EXPECT_TRUE(compare_in_tube(baseline, probes({}, {}), tol).pass);

  // Window [0.9, 1.9]: the sample at 1 s (0) and the curve at 1.9 s (0.9 of the way up).
  TubeResult result = compare_in_tube(baseline, probes({1.4}, {100.0}), tol);
  ASSERT_FALSE(result.pass);
  EXPECT_EQ(result.first_index, 1u);
  EXPECT_DOUBLE_EQ(result.lower, 0.0 - 0.5);
  EXPECT_DOUBLE_EQ(result.upper, 9.0 + 0.5);
  EXPECT_DOUBLE_EQ(result.expected, 4.0);  // 0.4 of the way up
  EXPECT_DOUBLE_EQ(result.worst_excess, (100.0 - 9.5) / 0.5);

  // Window [2, 3] ends on samples: the spike is in it.
  result = compare_in_tube(baseline, probes({2.5}, {11.0}), tol);
  ASSERT_FALSE(result.pass);
  EXPECT_DOUBLE_EQ(result.upper, 10.5);
  EXPECT_DOUBLE_EQ(result.worst_excess, (11.0 - 10.5) / 0.5);
  EXPECT_TRUE(compare_in_tube(baseline, probes({2.5}, {10.4}), tol).pass);
  EXPECT_TRUE(compare_in_tube(baseline, probes({2.5}, {-0.4}), tol).pass);

  // The spike seen from 0.6 s away fails, from 0.4 s away passes.
  result = compare_in_tube(baseline, probes({1.4, 2.6}, {10.0, 10.0}), tol);
  EXPECT_FALSE(result.pass);
  EXPECT_EQ(result.samples_outside, 2u);
  EXPECT_TRUE(compare_in_tube(baseline, probes({1.6, 2.4}, {10.0, 10.0}), tol).pass);
}

TEST(Tube, NaNInTheRunWhereTheBaselineIsFiniteFails) {
  const Series baseline = wave();
  Series current = baseline;
  current.values[200] = kNaN;
  TubeTolerance loose;
  loose.absolute = 1e3;
  loose.time = 0.1;
  const TubeResult result = compare_in_tube(baseline, current, loose);
  EXPECT_FALSE(result.pass);
  EXPECT_EQ(result.reason, "not finite");
  EXPECT_EQ(result.first_index, 200u);
  EXPECT_TRUE(std::isnan(result.got));
  EXPECT_TRUE(std::isinf(result.worst_excess));
}

TEST(Tube, NaNInBothAtTheSameSamplePasses) {
  // No collider: the penetration is NaN by definition, in both runs.
  const Series all_nan = sampled(20, [](double) { return kNaN; });
  EXPECT_TRUE(compare_in_tube(all_nan, all_nan, {}).pass);

  Series baseline = wave(50);
  baseline.values[7] = kNaN;
  EXPECT_TRUE(compare_in_tube(baseline, baseline, {}).pass);
  // The same kind of non-finite only: NaN is not +inf.
  Series current = baseline;
  current.values[7] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(compare_in_tube(baseline, current, {}).reason, "not finite");
}

TEST(Tube, FiniteWhereTheBaselineIsNaNFails) {
  const Series baseline = sampled(20, [](double) { return kNaN; });
  const Series current = sampled(20, [](double) { return 0.0; });
  TubeTolerance loose;
  loose.absolute = 1e3;
  const TubeResult result = compare_in_tube(baseline, current, loose);
  EXPECT_FALSE(result.pass);
  EXPECT_EQ(result.samples_outside, 20u);
  EXPECT_EQ(result.reason, "finite where the baseline is not");
  EXPECT_TRUE(std::isnan(result.expected));
}

TEST(Tube, RunThatStopsEarlyFailsNamingBothEnds) {
  const Series baseline = wave(301);  // to 3 s
  const Series current = wave(121);   // to 1.2 s, equal where it exists
  TubeTolerance tol;
  tol.time = 0.5;
  const TubeResult result = compare_in_tube(baseline, current, tol);
  EXPECT_FALSE(result.pass);
  EXPECT_EQ(result.samples_outside, 0u);
  EXPECT_EQ(result.reason, "run ends at t = 1.2 s, baseline at 3 s");
  EXPECT_EQ(result.first_index, current.times.size());
  EXPECT_DOUBLE_EQ(result.first_time, 3.0);
  EXPECT_DOUBLE_EQ(result.expected, baseline.values.back());
  EXPECT_TRUE(std::isnan(result.got));
  EXPECT_TRUE(std::isinf(result.worst_excess));

  // Short by less than the time tolerance passes.
  tol.time = 1.81;
  EXPECT_TRUE(compare_in_tube(baseline, current, tol).pass);
}

TEST(Tube, RunThatStartsLateFails) {
  const Series baseline = wave(301);
  Series current;
  for (std::size_t k = 50; k < baseline.times.size(); ++k) {
    current.times.push_back(baseline.times[k]);
    current.values.push_back(baseline.values[k]);
  }
  const TubeResult result = compare_in_tube(baseline, current, {});
  EXPECT_FALSE(result.pass);
  EXPECT_EQ(result.reason, "run starts at t = 0.5 s, baseline at 0 s");
}

TEST(Tube, ShortRunSaysSoEvenWhenSamplesAreOutsideAndStillNamesTheFirst) {
  const Series baseline = wave(301);
  Series current = wave(121);
  current.values[30] += 1.0;
  const TubeResult result = compare_in_tube(baseline, current, {});
  EXPECT_FALSE(result.pass);
  EXPECT_EQ(result.reason, "run ends at t = 1.2 s, baseline at 3 s");
  EXPECT_EQ(result.samples_outside, 1u);
  EXPECT_EQ(result.first_index, 30u);
}

TEST(Tube, SampleBeyondTheBaselinesTimeRangeFails) {
  const Series baseline = wave(301);  // to 3 s
  TubeTolerance tol;
  tol.absolute = 1e3;  // values do not matter here
  tol.time = 0.033;

  Series current = baseline;
  current.times.push_back(3.02);  // within 0.033 s of the baseline's end: compared with it
  current.values.push_back(baseline.values.back());
  EXPECT_TRUE(compare_in_tube(baseline, current, tol).pass);

  current.times.push_back(3.1);
  current.values.push_back(baseline.values.back());
  const TubeResult result = compare_in_tube(baseline, current, tol);
  EXPECT_FALSE(result.pass);
  EXPECT_EQ(result.samples_outside, 1u);
  EXPECT_EQ(result.first_index, current.times.size() - 1);
  EXPECT_EQ(result.reason, "no baseline sample within 0.033 s of t = 3.1 s");
  EXPECT_TRUE(std::isnan(result.expected));
  EXPECT_TRUE(std::isnan(result.lower));

  // Before the start as well.
  Series early = baseline;
  early.times.insert(early.times.begin(), -0.05);
  early.values.insert(early.values.begin(), 0.0);
  EXPECT_EQ(compare_in_tube(baseline, early, tol).first_index, 0u);
  EXPECT_FALSE(compare_in_tube(baseline, early, tol).pass);
}

TEST(Tube, TimesComputedTwoWaysDoNotFailAtTheEnds) {
  const Series baseline = sampled(301, [](double t) { return t; });
  Series current;
  double t = 0.0;
  for (std::size_t k = 0; k < 301; ++k) {
    current.times.push_back(t);
    current.values.push_back(t);
    t += kDt;  // a running sum: ends a few ulps away from 3
  }
  ASSERT_NE(current.times.back(), baseline.times.back());
  TubeTolerance tol;
  tol.absolute = 1e-9;
  const TubeResult result = compare_in_tube(baseline, current, tol);
  EXPECT_TRUE(result.pass) << result.reason;
}

TEST(Tube, EmptySeries) {
  EXPECT_TRUE(compare_in_tube({}, {}, {}).pass);

  const Series baseline = wave(90);
  const TubeResult no_run = compare_in_tube(baseline, {}, {});
  EXPECT_FALSE(no_run.pass);
  EXPECT_EQ(no_run.reason, "no samples, baseline has 90");
  EXPECT_TRUE(std::isinf(no_run.worst_excess));

  const TubeResult no_baseline = compare_in_tube({}, baseline, {});
  EXPECT_FALSE(no_baseline.pass);
  EXPECT_EQ(no_baseline.samples_outside, 90u);
  EXPECT_EQ(no_baseline.reason, "baseline has no samples, run has 90");
}

TEST(Tube, SingleSampleBaselineIsAPoint) {
  Series baseline;
  baseline.times = {1.0};
  baseline.values = {5.0};
  Series current = baseline;
  EXPECT_TRUE(compare_in_tube(baseline, current, {}).pass);
  current.values = {5.5};
  EXPECT_FALSE(compare_in_tube(baseline, current, {}).pass);
}

TEST(Tube, BadArgumentsThrow) {
  Series mismatched = wave(10);
  mismatched.values.pop_back();
  const Series good = wave(10);
  EXPECT_THROW(compare_in_tube(mismatched, good, {}), std::invalid_argument);
  EXPECT_THROW(compare_in_tube(good, mismatched, {}), std::invalid_argument);

  Series unordered = good;
  unordered.times[4] = unordered.times[3];
  EXPECT_THROW(compare_in_tube(unordered, good, {}), std::invalid_argument);
  Series nan_time = good;
  nan_time.times[0] = kNaN;
  EXPECT_THROW(compare_in_tube(good, nan_time, {}), std::invalid_argument);

  TubeTolerance negative;
  negative.time = -1.0;
  EXPECT_THROW(compare_in_tube(good, good, negative), std::invalid_argument);
  TubeTolerance nan_tolerance;
  nan_tolerance.absolute = kNaN;
  EXPECT_THROW(compare_in_tube(good, good, nan_tolerance), std::invalid_argument);
}

TEST(Tube, TheWorstSampleIsTheFarthestOutsideNotTheFirst) {
  const Series baseline = sampled(20, [](double) { return 1.0; });
  Series now = baseline;
  now.values[5] = 1.3;   // 0.2 beyond the band's top 1.1
  now.values[12] = 0.5;  // 0.4 below its bottom 0.9: the farther
  now.values[15] = 0.6;
  TubeTolerance tol;
  tol.absolute = 0.1;
  const TubeResult result = compare_in_tube(baseline, now, tol);
  ASSERT_FALSE(result.pass);
  EXPECT_EQ(result.first_index, 5u);
  EXPECT_EQ(result.samples_outside, 3u);
  EXPECT_EQ(result.worst_index, 12u);
  EXPECT_DOUBLE_EQ(result.worst_time, 12 * kDt);
  EXPECT_NEAR(result.worst_distance, 0.4, 1e-12);
  EXPECT_NEAR(result.worst_excess, 0.4 / 0.1, 1e-9);

  // With a zero tolerance every excess is infinite; the distance still finds the worst.
  const TubeResult exact = compare_in_tube(baseline, now, {});
  EXPECT_TRUE(std::isinf(exact.worst_excess));
  EXPECT_EQ(exact.worst_index, 12u);
  EXPECT_NEAR(exact.worst_distance, 0.5, 1e-12);

  // Nothing outside: no worst sample.
  const TubeResult inside = compare_in_tube(baseline, baseline, tol);
  EXPECT_EQ(inside.worst_index, baseline.times.size());
  EXPECT_EQ(inside.worst_distance, 0.0);
}

// The range a plot of the band draws is the window the comparison reads: the curve at the
// window's ends and the samples inside, finite points only.
TEST(TubeRange, IsTheWindowsFiniteMinAndMax) {
  const Series baseline{{0.0, 1.0, 2.0, 3.0}, {0.0, 5.0, 1.0, std::nan("")}};
  const std::optional<TubeRange> around_one = tube_range(baseline, 1.0, 0.5);
  ASSERT_TRUE(around_one.has_value());
  EXPECT_DOUBLE_EQ(around_one->min, 2.5);                     // the curve at t = 0.5
  EXPECT_DOUBLE_EQ(around_one->max, 5.0);                     // the sample at t = 1
  EXPECT_FALSE(tube_range(baseline, 3.0, 0.0).has_value());   // only a NaN there
  EXPECT_FALSE(tube_range(baseline, 10.0, 1.0).has_value());  // no baseline within the window
  EXPECT_FALSE(tube_range(Series{}, 0.0, 1.0).has_value());
}

}  // namespace
}  // namespace clothcmp
