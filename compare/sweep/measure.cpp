#include "compare/sweep/measure.h"

#include <string_view>
#include <vector>

#include "core/text.h"

namespace clothcmp {

const char* measure_name(ErrorMeasure measure) {
  switch (measure) {
    case ErrorMeasure::rms_mean:
      return "rms_mean";
    case ErrorMeasure::rms_last:
      return "rms_last";
    case ErrorMeasure::chamfer_last:
      return "chamfer_last";
    case ErrorMeasure::centre_height:
      return "centre_height";
    case ErrorMeasure::drape_last:
      return "drape_last";
    case ErrorMeasure::rms_fall:
      return "rms_fall";
    case ErrorMeasure::rms_impact:
      return "rms_impact";
    case ErrorMeasure::rms_settling:
      return "rms_settling";
    case ErrorMeasure::rms_rest:
      return "rms_rest";
  }
  return "?";
}

const char* measure_description(ErrorMeasure measure) {
  switch (measure) {
    case ErrorMeasure::rms_mean:
      return "time-averaged RMS vertex distance";
    case ErrorMeasure::rms_last:
      return "RMS vertex distance at the last frame";
    case ErrorMeasure::chamfer_last:
      return "Chamfer distance at the last frame";
    case ErrorMeasure::centre_height:
      return "time-averaged centre-of-mass height difference";
    case ErrorMeasure::drape_last:
      return "drape coefficient difference at the last frame";
    case ErrorMeasure::rms_fall:
      return "RMS vertex distance at the end of the fall";
    case ErrorMeasure::rms_impact:
      return "RMS vertex distance at the end of the impact";
    case ErrorMeasure::rms_settling:
      return "RMS vertex distance at the end of the settling";
    case ErrorMeasure::rms_rest:
      return "RMS vertex distance at the end of the rest";
  }
  return "?";
}

bool fold_insensitive(ErrorMeasure measure) {
  return measure == ErrorMeasure::chamfer_last || measure == ErrorMeasure::centre_height ||
         measure == ErrorMeasure::drape_last;
}

const char* measure_unit(ErrorMeasure measure) {
  return measure == ErrorMeasure::drape_last ? "%" : "mm";
}

double measure_scale(ErrorMeasure measure) {
  return measure == ErrorMeasure::drape_last ? 100.0 : 1e3;
}

std::string with_unit(ErrorMeasure measure, double value) {
  return format_text("%.3g %s", value * measure_scale(measure), measure_unit(measure));
}

ErrorMeasure parse_measure(const std::string& name, const std::string& origin) {
  std::vector<std::string_view> names;
  for (ErrorMeasure m : kAllMeasures) {
    if (name == measure_name(m)) return m;
    names.push_back(measure_name(m));
  }
  throw BadInput(origin + ": expected one of " + join(names) + ", got \"" + name + "\"");
}

}  // namespace clothcmp
