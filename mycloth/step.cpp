// One step of mycloth, top down: the integrator moves the cloth, then the stages CS184
// runs after it. The `verlet` integrator is CS184's order exactly: forces, Verlet,
// self-collision, colliders, deformation cap.
#include "mycloth/mycloth.h"

namespace mycloth {

void step(const Model& model, const Setup& setup, State& state) {
  if (state.failure.failed) return;
  const Options& options = setup.options;

  switch (options.integrator) {
    case Integrator::verlet:
      accumulate_forces(model, setup, state);
      integrate_verlet(model, setup, state);
      break;
    case Integrator::symplectic_euler:
      accumulate_forces(model, setup, state);
      integrate_symplectic_euler(model, setup, state);
      break;
    case Integrator::implicit_euler:
      integrate_implicit_euler(model, setup, state);
      break;
    case Integrator::xpbd:
      integrate_xpbd(model, setup, state);
      break;
  }
  if (options.self_collision && !state.failure.failed) self_collide(model, options, state);
  if (!state.failure.failed) {
    if (!model.spheres.empty() || !model.planes.empty()) collide(model, setup, state);
    if (options.deformation_cap) limit_deformation(model, setup, state);
    if (has_velocity_state(options.integrator)) update_velocities(model, setup, state);
  }

  state.step_count += 1;
  state.time = static_cast<double>(state.step_count) * setup.dt;
  // A failure is dated at the end of the step it happened in, whichever stage found it.
  if (state.failure.failed) {
    state.failure.time = state.time;
  } else {
    check_finite(model, state);
  }
}

}  // namespace mycloth
