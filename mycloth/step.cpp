// One step of mycloth, top down: the integrator moves the cloth, then the stages CS184
// runs after it. The `verlet` integrator is CS184's order exactly: forces, Verlet,
// self-collision, colliders, deformation cap (constraint_passes repeats the last two).
#include <algorithm>
#include <cstdint>

#include "mycloth/mycloth.h"

namespace mycloth {

namespace {

// CS184's colliders, then its cap; with Options::constraint_passes > 1, again until a pass
// of the cap shortens nothing (the colliders' pass before it then holds too), at most that
// many times, the colliders last when the cap did not settle.
void colliders_and_cap(const Model& model, const Setup& setup, State& state) {
  const Options& options = setup.options;
  // Bullet's contact rule ran with the integrator (it acts on velocities).
  const bool colliders = (!model.spheres.empty() || !model.planes.empty()) &&
                         options.contact_rule == ContactRule::cs184;
  const std::int64_t cap_steps = state.counters.cap_steps;
  bool settled = false;
  for (int pass = 0; pass < options.constraint_passes && !settled; ++pass) {
    if (colliders) collide(model, setup, state);
    const std::int64_t corrections = state.counters.cap_corrections;
    if (options.deformation_cap) limit_deformation(model, setup, state);
    settled = state.counters.cap_corrections == corrections;
  }
  if (options.constraint_passes > 1) {
    if (!settled && colliders) collide(model, setup, state);
    // A step counts once however many of its passes shortened a spring.
    state.counters.cap_steps = std::min(state.counters.cap_steps, cap_steps + 1);
  }
}

}  // namespace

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
      if (options.contact_rule == ContactRule::bullet_deformable) {
        collide_bullet_deformable(model, setup, state);
      }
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
    colliders_and_cap(model, setup, state);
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
