#pragma once
// The error measures a sweep takes of each run against its family's reference, and can rank
// configurations by (docs/metrics.md, "Error against a converged run"). A measure is a figure
// of the one table (core/figure_table.h) read at a time: averaged over frames 1..N, at the
// last frame N, or at the last frame of a phase of the reference run (core/shape_figures.h's
// run_phases: fall, impact, settling, rest). A pair figure is taken of the run and the
// reference; a run figure, as |the run's value - the reference's|. The measure's unit, its
// description and whether it is fold-insensitive are its figure's.
#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>

#include "core/figure_table.h"
#include "core/shape_figures.h"

namespace clothcmp {

// The measures, in the order of kMeasures' rows (and of every table and file of a sweep).
enum class ErrorMeasure {
  rms_mean,
  rms_last,
  chamfer_last,
  centre_height,
  drape_last,
  rms_fall,
  rms_impact,
  rms_settling,
  rms_rest
};

// Every measure of one run; NaN when unknown (a failed run, a missing phase).
struct ErrorFigures {
  static constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  double rms_mean = kUnknown;       // m, mean over frames 1..N of the RMS vertex distance
  double rms_last = kUnknown;       // m, RMS vertex distance at the last frame
  double chamfer_last = kUnknown;   // m, Chamfer distance at the last frame (fold-insensitive)
  double centre_height = kUnknown;  // m, mean over frames 1..N of |centre-of-mass height
                                    // difference| (fold-insensitive)
  double drape_last = kUnknown;     // |drape coefficient difference| at the last frame
                                    // (a fraction; fold-insensitive)
  double rms_fall = kUnknown;       // m, RMS vertex distance at the last frame of each phase
  double rms_impact = kUnknown;     //    of the reference run (set_phase_errors)
  double rms_settling = kUnknown;
  double rms_rest = kUnknown;
  double value(ErrorMeasure measure) const;
  double& at(ErrorMeasure measure);
};

// When a measure reads its figure.
enum class MeasuredAt { mean_over_frames, last_frame, end_of_phase };

struct MeasureDefinition {
  ErrorMeasure measure;
  std::string_view name;  // sweep.csv's column, sweep.json's key, --measure's value
  FigureId figure;
  MeasuredAt at;
  double ErrorFigures::*value;  // where ErrorFigures keeps it
  // For end_of_phase: the phase's name and where the reference's RunPhases keep it.
  std::string_view phase = {};
  FrameRange RunPhases::*phase_range = nullptr;
};

inline constexpr std::array kMeasures = {
    MeasureDefinition{ErrorMeasure::rms_mean, "rms_mean", FigureId::rms,
                      MeasuredAt::mean_over_frames, &ErrorFigures::rms_mean},
    MeasureDefinition{ErrorMeasure::rms_last, "rms_last", FigureId::rms, MeasuredAt::last_frame,
                      &ErrorFigures::rms_last},
    MeasureDefinition{ErrorMeasure::chamfer_last, "chamfer_last", FigureId::chamfer,
                      MeasuredAt::last_frame, &ErrorFigures::chamfer_last},
    MeasureDefinition{ErrorMeasure::centre_height, "centre_height", FigureId::centre_height,
                      MeasuredAt::mean_over_frames, &ErrorFigures::centre_height},
    MeasureDefinition{ErrorMeasure::drape_last, "drape_last", FigureId::drape_coefficient,
                      MeasuredAt::last_frame, &ErrorFigures::drape_last},
    MeasureDefinition{ErrorMeasure::rms_fall, "rms_fall", FigureId::rms, MeasuredAt::end_of_phase,
                      &ErrorFigures::rms_fall, "fall", &RunPhases::fall},
    MeasureDefinition{ErrorMeasure::rms_impact, "rms_impact", FigureId::rms,
                      MeasuredAt::end_of_phase, &ErrorFigures::rms_impact, "impact",
                      &RunPhases::impact},
    MeasureDefinition{ErrorMeasure::rms_settling, "rms_settling", FigureId::rms,
                      MeasuredAt::end_of_phase, &ErrorFigures::rms_settling, "settling",
                      &RunPhases::settling},
    MeasureDefinition{ErrorMeasure::rms_rest, "rms_rest", FigureId::rms, MeasuredAt::end_of_phase,
                      &ErrorFigures::rms_rest, "rest", &RunPhases::rest},
};
inline constexpr std::size_t kMeasureCount = kMeasures.size();

constexpr const MeasureDefinition& measure_definition(ErrorMeasure measure) {
  return kMeasures[static_cast<std::size_t>(measure)];
}

// The rows are in ErrorMeasure's order; the phase measures read the RMS vertex distance
// (the series set_phase_errors reads).
static_assert([] {
  for (std::size_t i = 0; i < kMeasures.size(); ++i) {
    const MeasureDefinition& m = kMeasures[i];
    if (static_cast<std::size_t>(m.measure) != i) return false;
    if ((m.at == MeasuredAt::end_of_phase) != (m.phase_range != nullptr)) return false;
    if (m.at == MeasuredAt::end_of_phase && m.figure != FigureId::rms) return false;
  }
  return true;
}());

inline constexpr std::array<ErrorMeasure, kMeasureCount> kAllMeasures = [] {
  std::array<ErrorMeasure, kMeasureCount> all{};
  for (std::size_t i = 0; i < kMeasureCount; ++i) all[i] = kMeasures[i].measure;
  return all;
}();

// "rms_mean": the row's name (a literal, so the pointer is to a terminated string).
const char* measure_name(ErrorMeasure measure);
// "time-averaged RMS vertex distance", "drape coefficient difference at the last frame".
std::string measure_description(ErrorMeasure measure);
// Its figure does not depend on which vertex lies in which fold (core/figure_table.h).
constexpr bool fold_insensitive(ErrorMeasure measure) {
  return figure(measure_definition(measure).figure).fold_insensitive;
}
// The unit a measure is shown in, its figure's ("mm", or "%" for the drape coefficient's
// percentage points; a literal, so the pointer is to a terminated string), and the factor
// from its stored value (m, or a fraction) to that unit.
const char* measure_unit(ErrorMeasure measure);
double measure_scale(ErrorMeasure measure);
// A stored value of `measure` shown with its unit: "3.2 mm", "0.41 %".
std::string with_unit(ErrorMeasure measure, double value);
// The measure named `name`. Throws BadInput naming `origin` and the measures.
ErrorMeasure parse_measure(const std::string& name, const std::string& origin);

}  // namespace clothcmp
