#pragma once
// The solver registry: every name a user can pass to --solver / --solvers.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "core/solver.h"

namespace clothcmp {

// "mycloth", "bullet-classic", "bullet-deformable".
const std::vector<std::string>& solver_names();

// Throws std::invalid_argument for an unknown name (the message lists the known ones)
// and SceneError when the scene cannot be run by that solver.
std::unique_ptr<Solver> make_solver(std::string_view name, const Model& model,
                                    const SceneDef& scene);

}  // namespace clothcmp
