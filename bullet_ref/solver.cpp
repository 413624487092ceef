// Placeholder until the Bullet paths land (issue 3).
#include "bullet_ref/bullet_ref.h"

namespace bullet_ref {

std::unique_ptr<clothcmp::Solver> make_solver(Path, const clothcmp::Model&,
                                              const clothcmp::SceneDef&) {
  throw clothcmp::SceneError("bullet solvers are not built yet");
}

}  // namespace bullet_ref
