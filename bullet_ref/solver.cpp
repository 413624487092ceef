// Entry points: the two Bullet solvers and the body inspection used by tests.
#include "bullet_ref/bullet_ref.h"
#include "bullet_ref/internal.h"

namespace bullet_ref {

namespace {

std::unique_ptr<internal::BodySolver> make_body_solver(Path path, const clothcmp::Model& model,
                                                       const clothcmp::SceneDef& scene) {
  BulletParameters parameters = map_parameters(path, model, scene);
  return path == Path::classic ? internal::make_classic(model, std::move(parameters))
                               : internal::make_deformable(model, std::move(parameters));
}

}  // namespace

bool uses_double_precision() { return sizeof(btScalar) == sizeof(double); }
int bullet_version() { return btGetVersion(); }

std::unique_ptr<clothcmp::Solver> make_solver(Path path, const clothcmp::Model& model,
                                              const clothcmp::SceneDef& scene) {
  return make_body_solver(path, model, scene);
}

std::unique_ptr<clothcmp::Solver> make_solver(const clothcmp::Model& model,
                                              BulletParameters parameters) {
  return parameters.path == Path::classic ? internal::make_classic(model, std::move(parameters))
                                          : internal::make_deformable(model, std::move(parameters));
}

Topology inspect(Path path, const clothcmp::Model& model, const clothcmp::SceneDef& scene,
                 int steps) {
  auto solver = make_body_solver(path, model, scene);
  for (int i = 0; i < steps; ++i) solver->step();
  return internal::read_topology(solver->body());
}

}  // namespace bullet_ref
