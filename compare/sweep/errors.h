#pragma once
// The distances of a run to its family's reference, per measure (docs/metrics.md, "Error
// against a converged run"), and the phases of a reference run where the rms_<phase>
// figures are read.
#include <cstdint>
#include <span>
#include <vector>

#include "compare/sweep/measure.h"
#include "core/frame_store.h"
#include "core/model.h"
#include "core/shape_figures.h"

namespace clothcmp {

// Distances of one run's frames to a reference's (ErrorFigures, compare/sweep/measure.h),
// accumulated frame by frame so a run need not be kept: each measure of the whole run is its
// figure (kMeasures) averaged over frames 1..N or taken at frame N; the RMS series it keeps
// is what the phase measures read.
class ErrorAccumulator {
 public:
  // `reference`: positions at every frame (may be null or short: the figures are NaN).
  ErrorAccumulator(const Model& model, const FrameStore* reference);
  // Frames in order from 0.
  void add(std::int64_t frame, std::span<const Vec3> positions);
  // Figures over the frames added (the phase figures NaN: set_phase_errors); NaN when the
  // run or the reference did not reach the model's last frame.
  ErrorFigures finish() const;
  // The RMS vertex distance at every frame added (NaN where the reference has none).
  const std::vector<double>& rms_series() const { return rms_series_; }

 private:
  const Model& model_;
  const FrameStore* reference_;
  std::vector<Vec3> last_;
  std::int64_t frames_ = 0;  // frames added
  double rms_sum_ = 0.0;
  double rms_last_ = 0.0;
  double centre_sum_ = 0.0;
  std::vector<double> rms_series_;
  bool reference_short_ = false;
};

// The phases of a reference run: run_phases on its kinetic energy per frame and its contact
// area (core/shape_figures.h's contact_areas().any_area of each kept frame).
RunPhases sweep_phases(const Model& model, std::span<const double> times,
                       std::span<const double> kinetic, const FrameStore& frames);
// rms_fall ... rms_rest of `figures`: the RMS vertex distance at the last frame of each
// phase, from a run's rms_series; NaN for a phase that does not exist (e.g. no rest: the
// reference still moves at its end) or a frame the series does not reach, and all NaN
// when the run's whole-run figures are unknown.
void set_phase_errors(ErrorFigures& figures, std::span<const double> rms_series,
                      const RunPhases& phases);

}  // namespace clothcmp
