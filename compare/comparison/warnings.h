#pragma once
// What a reader of a comparison's numbers must know about its runs: a run still moving at
// the end, CS184's deformation cap acting (or exceeded), a scene setting that a solver run
// does not read (the registry's SceneKeys), an explicit run that broke a rule at a step under
// the explicit bound of the linear spring system (core/step_bound.h: no promise of a stable
// step), and each solver's own note (bullet-classic's stiffness; SolverEntry::comparison_note).
// In summary.json, report.html and the terminal.
#include <string>
#include <vector>

#include "compare/comparison/compare.h"
#include "core/scene.h"

namespace clothcmp {

std::vector<std::string> comparison_warnings(const SceneDef& scene,
                                             const std::vector<SampledRun>& runs);

// The report's section (id "warnings"); "" when there is none.
std::string warnings_html(const std::vector<std::string>& warnings);

}  // namespace clothcmp
