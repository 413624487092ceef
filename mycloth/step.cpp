// One step of mycloth, top down. The `verlet` integrator is CS184's order exactly:
// forces, Verlet, self-collision, colliders, deformation cap.
#include "mycloth/mycloth.h"

namespace mycloth {

void step(const Model& model, const Setup& setup, State& state) {
  if (state.failure.failed) return;
  const Options& options = setup.options;

  accumulate_forces(model, setup, state);
  integrate_verlet(model, state);
  if (options.self_collision) self_collide(model, options, state);
  if (!model.spheres.empty() || !model.planes.empty()) collide(model, state);
  if (options.deformation_cap) limit_deformation(model, setup, state);

  state.step_count += 1;
  state.time = static_cast<double>(state.step_count) * model.dt;
  check_finite(model, state);
}

}  // namespace mycloth
