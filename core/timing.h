#pragma once
// The one place where a time step is checked against the frame interval. Every solver is
// sampled at the scene's frame times, so its step must divide the frame interval into a
// whole number of steps; the scene loader, the solver options and the run loop all ask
// here, with one tolerance.
namespace clothcmp {

// Relative tolerance of "divides": |steps * dt - interval| <= kStepDivideTolerance * interval.
inline constexpr double kStepDivideTolerance = 1e-9;

// The number of steps of length dt in `interval`, or 0 when dt does not divide it (or is
// not a finite positive number, or the count exceeds INT_MAX).
int steps_in_interval(double interval, double dt);

}  // namespace clothcmp
