#pragma once
// The error figures a sweep measures and can rank configurations by (docs/metrics.md, "Error
// against a converged run"): their names, descriptions and units.
#include <array>
#include <cstddef>
#include <string>

namespace clothcmp {

// Vertex RMS over the whole run and at the last frame, the fold-insensitive Chamfer distance
// at the last frame, centre-of-mass height (time-averaged) and drape coefficient at the last
// frame (a fraction, shown in percentage points; every other measure is a length in metres,
// shown in mm), and the RMS at the end of each phase of the reference run (fall, impact,
// settling, rest: core/shape_figures.h's run_phases on the reference's kinetic energy and
// contact).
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
inline constexpr std::size_t kMeasureCount = 9;
inline constexpr std::array<ErrorMeasure, kMeasureCount> kAllMeasures = {
    ErrorMeasure::rms_mean,      ErrorMeasure::rms_last,     ErrorMeasure::chamfer_last,
    ErrorMeasure::centre_height, ErrorMeasure::drape_last,   ErrorMeasure::rms_fall,
    ErrorMeasure::rms_impact,    ErrorMeasure::rms_settling, ErrorMeasure::rms_rest};
const char* measure_name(ErrorMeasure measure);
const char* measure_description(ErrorMeasure measure);
// Chamfer, centre height and drape coefficient: they do not depend on which vertex lies
// in which fold.
bool fold_insensitive(ErrorMeasure measure);
// The unit a measure is shown in ("mm", or "%" for the drape coefficient's percentage
// points) and the factor from its stored value (m, or a fraction) to that unit.
const char* measure_unit(ErrorMeasure measure);
double measure_scale(ErrorMeasure measure);
// A stored value of `measure` shown with its unit: "3.2 mm", "0.41 %".
std::string with_unit(ErrorMeasure measure, double value);
// The measure named `name`. Throws BadInput naming `origin` and the measures.
ErrorMeasure parse_measure(const std::string& name, const std::string& origin);

}  // namespace clothcmp
