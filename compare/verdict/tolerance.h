#pragma once
// What a gap must be resolved to for an agreement to mean something. A verdict "within
// error" says the two models are no farther apart than the error bars e_a + e_b; when those
// bars are wider than what matters for the figure, the agreement says nothing, and the
// verdict is "unresolved" instead. Defaults scale with the scene (docs/verdict.md):
//   positions  0.5 % of the cloth's size (5 mm on a 1 m cloth),
//   ratios     one percentage point (drape coefficient, contact fraction, a relative
//              energy difference),
//   energies   1 % of the energy scale KE(0) + elastic(0) + M |g| L (docs/stability.md).
// A scene's compare.tolerance sets a figure's own, by metrics column name in SI units.
#include <map>
#include <string>
#include <vector>

#include "compare/figures/figures.h"
#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"

namespace clothcmp {

inline constexpr double kPositionToleranceOfClothSize = 0.005;
inline constexpr double kRatioTolerance = 0.01;
inline constexpr double kEnergyToleranceOfScale = 0.01;

struct FigureTolerances {
  double length = 0.0;  // m
  double ratio = kRatioTolerance;
  double energy = 0.0;                  // J
  std::map<std::string, double> given;  // the scene's compare.tolerance
  // The tolerance of one column in its SI unit; infinity for a column with none.
  double of(const MetricsColumn& column) const;
};

// Throws BadInput naming the scene file and /compare/tolerance/NAME for a name of the
// scene's compare.tolerance that is not one of `columns` with an error bar.
void check_tolerance_names(const SceneDef& scene, const std::vector<MetricsColumn>& columns);

// The scene's tolerances (names checked by check_tolerance_names); `initial`: the energies
// of the first run's initial state.
FigureTolerances figure_tolerances(const SceneDef& scene, const Model& model,
                                   const Energies& initial);

}  // namespace clothcmp
