// steps_in_interval (core/timing.h): the one check of a time step against the frame
// interval. The count when dt divides it to a relative 1e-9, else 0; 0 for a dt or an
// interval that is not a finite positive number, and for counts beyond INT_MAX.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <limits>

#include "core/timing.h"

namespace clothcmp {
namespace {

using Limits = std::numeric_limits<double>;

TEST(StepsInInterval, CountsStepsThatDivide) {
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 1.0 / 2700.0), 30);
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 1.0 / 90.0 / 30.0), 30);
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 1.0 / 90.0), 1);
  EXPECT_EQ(steps_in_interval(1.0 / 60.0, 1.0 / 600.0), 10);
  EXPECT_EQ(steps_in_interval(0.5, 0.125), 4);
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 1.0 / 810.0), 9);
  // A dt written with 16 significant digits, as JSON files give it.
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 0.0005555555555555556), 20);
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 0.0012345679012345679), 9);
}

TEST(StepsInInterval, RefusesStepsThatDoNotDivide) {
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 0.004), 0);         // 2.78 steps
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 0.001), 0);         // 11.1 steps
  EXPECT_EQ(steps_in_interval(1.0, 0.3), 0);                  // 3.33 steps
  EXPECT_EQ(steps_in_interval(1.0, 1.5), 0);                  // 0.67: rounds to 1, does not fit
  EXPECT_EQ(steps_in_interval(1.0, 2.5), 0);                  // 0.4 steps
  EXPECT_EQ(steps_in_interval(1.0, 2.0), 0);                  // half a step: rounds to 1, too long
  EXPECT_EQ(steps_in_interval(1.0 / 90.0, 1.0 / 2701.0), 0);  // 30.01 steps
}

// |steps * dt - interval| <= 1e-9 interval: a step 0.9e-9 (relative) off divides, one
// 1.1e-9 off does not, on either side.
TEST(StepsInInterval, ToleranceEdge) {
  ASSERT_EQ(kStepDivideTolerance, 1e-9);
  const double interval = 1.0 / 90.0;
  const double exact = interval / 30.0;
  EXPECT_EQ(steps_in_interval(interval, exact * (1.0 + 0.9e-9)), 30);
  EXPECT_EQ(steps_in_interval(interval, exact * (1.0 - 0.9e-9)), 30);
  EXPECT_EQ(steps_in_interval(interval, exact * (1.0 + 1.1e-9)), 0);
  EXPECT_EQ(steps_in_interval(interval, exact * (1.0 - 1.1e-9)), 0);
  // The tolerance is relative to the interval, whatever its size.
  for (const double scale : {1e-6, 1.0, 1e6}) {
    EXPECT_EQ(steps_in_interval(scale, scale / 7.0 * (1.0 + 0.9e-9)), 7) << scale;
    EXPECT_EQ(steps_in_interval(scale, scale / 7.0 * (1.0 + 1.1e-9)), 0) << scale;
  }
}

TEST(StepsInInterval, ZeroNegativeInfiniteAndNanAreRefused) {
  const double bad[] = {
      0.0, -0.0, -1.0 / 2700.0, -1.0, Limits::infinity(), -Limits::infinity(), Limits::quiet_NaN()};
  for (const double value : bad) {
    EXPECT_EQ(steps_in_interval(1.0 / 90.0, value), 0) << "dt " << value;
    EXPECT_EQ(steps_in_interval(value, 1.0 / 2700.0), 0) << "interval " << value;
    EXPECT_EQ(steps_in_interval(value, value), 0) << "both " << value;
  }
  // Both negative: -1 / -0.1 would be 10 steps.
  EXPECT_EQ(steps_in_interval(-1.0, -0.1), 0);
  // The smallest subnormal step: the count overflows to +inf.
  EXPECT_EQ(steps_in_interval(1.0, Limits::denorm_min()), 0);
}

TEST(StepsInInterval, HugeCounts) {
  EXPECT_EQ(steps_in_interval(1.0, 1e-6), 1000000);
  EXPECT_EQ(steps_in_interval(1.0, 1.0 / 1e9), 1000000000);
  EXPECT_EQ(steps_in_interval(2147483646.0, 1.0), 2147483646);  // INT_MAX - 1
  EXPECT_EQ(steps_in_interval(4294967296.0, 1.0), 0);           // 2^32: no int holds it
  EXPECT_EQ(steps_in_interval(1e300, 1.0), 0);
  EXPECT_EQ(steps_in_interval(1.0, 1e-300), 0);
  EXPECT_EQ(steps_in_interval(Limits::max(), Limits::min()), 0);
}

// KNOWN ISSUE (reported, fails): the header promises 0 only when the count "exceeds
// INT_MAX", but a count of exactly INT_MAX is refused too (the code tests ratio < INT_MAX).
TEST(StepsInInterval, CountOfExactlyIntMaxIsAccepted) {
  EXPECT_EQ(steps_in_interval(2147483647.0, 1.0), INT_MAX);
}

}  // namespace
}  // namespace clothcmp
