// Stage 2 of symplectic_euler: semi-implicit Euler, the integrator of Bullet's explicit
// deformable path:
//   v_new = keep (v + a dt),   x_new = x + v_new dt,   a = F / m,
// with keep the damping law's velocity factor per step. Pinned points do not move.
#include "mycloth/mycloth.h"

namespace mycloth {

void integrate_symplectic_euler(const Model& model, const Setup& setup, State& state) {
  const double keep = setup.velocity_keep;
  const double dt = setup.dt;
  const int n = static_cast<int>(state.position.size());
  double* __restrict x = state.position.data()->data();
  double* __restrict previous = state.previous_position.data()->data();
  double* __restrict predicted = state.predicted_position.data()->data();
  double* __restrict v = state.velocity.data()->data();
  const double* __restrict force = state.force.data()->data();
  const double* __restrict mass = model.mass.data();
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const int t = 3 * i + axis;
      const double now = x[t];
      v[t] = keep * (v[t] + force[t] / mass[i] * dt);
      x[t] = now + v[t] * dt;
      previous[t] = now;
      predicted[t] = x[t];
    }
  }
  for (const int i : model.pinned_indices) {
    state.position[i] = model.initial_positions[i];
    state.previous_position[i] = model.initial_positions[i];
    state.predicted_position[i] = model.initial_positions[i];
    state.velocity[i] = Vec3::Zero();
  }
}

}  // namespace mycloth
