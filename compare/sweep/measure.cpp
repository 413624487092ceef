#include "compare/sweep/measure.h"

#include <vector>

#include "core/text.h"

namespace clothcmp {

double ErrorFigures::value(ErrorMeasure measure) const {
  return this->*measure_definition(measure).value;
}

double& ErrorFigures::at(ErrorMeasure measure) { return this->*measure_definition(measure).value; }

const char* measure_name(ErrorMeasure measure) { return measure_definition(measure).name.data(); }

std::string measure_description(ErrorMeasure measure) {
  const MeasureDefinition& m = measure_definition(measure);
  const Figure& f = figure(m.figure);
  std::string text(f.label);
  if (f.of == FigureOf::run) text += " difference";
  switch (m.at) {
    case MeasuredAt::mean_over_frames:
      return "time-averaged " + text;
    case MeasuredAt::last_frame:
      return text + " at the last frame";
    case MeasuredAt::end_of_phase:
      return text + " at the end of the " + std::string(m.phase);
  }
  return text;
}

const char* measure_unit(ErrorMeasure measure) {
  return figure(measure_definition(measure).figure).unit.shown.data();
}

double measure_scale(ErrorMeasure measure) {
  return figure(measure_definition(measure).figure).unit.scale;
}

std::string with_unit(ErrorMeasure measure, double value) {
  return format_text("%.3g %s", value * measure_scale(measure), measure_unit(measure));
}

ErrorMeasure parse_measure(const std::string& name, const std::string& origin) {
  std::vector<std::string_view> names;
  for (const MeasureDefinition& m : kMeasures) {
    if (name == m.name) return m.measure;
    names.push_back(m.name);
  }
  throw BadInput(origin + ": expected one of " + join(names) + ", got \"" + name + "\"");
}

}  // namespace clothcmp
