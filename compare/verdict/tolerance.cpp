#include "compare/verdict/tolerance.h"

#include <algorithm>
#include <limits>

#include "compare/verdict/refinement.h"
#include "core/json_input.h"
#include "core/stability.h"

namespace clothcmp {

double FigureTolerances::of(const MetricsColumn& column) const {
  if (const auto it = given.find(column.name); it != given.end()) return it->second;
  const std::string_view si = column.unit().si;
  if (si == "m") return length;
  if (si == "J") return energy;
  if (si == "1") return ratio;
  return std::numeric_limits<double>::infinity();
}

void check_tolerance_names(const SceneDef& scene, const std::vector<MetricsColumn>& columns) {
  std::string names;
  for (const MetricsColumn& column : columns) {
    if (has_error_bar(column)) names += (names.empty() ? "" : ", ") + column.name;
  }
  for (const auto& given : scene.compare.tolerance) {
    const std::string& name = given.first;
    const bool known = std::any_of(columns.begin(), columns.end(), [&](const MetricsColumn& c) {
      return c.name == name && has_error_bar(c);
    });
    if (!known) {
      throw BadInput((scene.source.empty() ? std::string("scene") : scene.source) +
                     ": /compare/tolerance/" + json_pointer_token(name) +
                     ": expected a figure with an error bar (" + names + "), got \"" +
                     one_line(name) + "\"");
    }
  }
}

FigureTolerances figure_tolerances(const SceneDef& scene, const Model& model,
                                   const Energies& initial) {
  FigureTolerances t;
  t.length = kPositionToleranceOfClothSize * std::max(scene.cloth.width, scene.cloth.height);
  t.energy =
      kEnergyToleranceOfScale * stability_bounds(model, scene.stability, initial).energy_scale;
  for (const auto& [name, value] : scene.compare.tolerance) t.given[name] = value;
  return t;
}

}  // namespace clothcmp
