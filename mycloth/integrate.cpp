// Stage 2: Verlet with CS184's percent damping,
//   x_new = x + (1 - d/100) (x - x_prev) + a dt^2,   a = F / m.
// Pinned points do not move.
#include "mycloth/mycloth.h"

namespace mycloth {

void integrate_verlet(const Model& model, State& state) {
  const double keep = 1.0 - model.damping_percent / 100.0;
  const double dt2 = model.dt * model.dt;
  const int n = static_cast<int>(state.position.size());
  double* __restrict x = state.position.data()->data();
  double* __restrict previous = state.previous_position.data()->data();
  const double* __restrict force = state.force.data()->data();
  const double* __restrict mass = model.mass.data();
  // Every point is stepped branch-free so the loop vectorises; pinned points are put
  // back afterwards (no stage ever moves them, so they sit at their initial position).
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const int t = 3 * i + axis;
      const double now = x[t];
      x[t] = now + keep * (now - previous[t]) + force[t] / mass[i] * dt2;
      previous[t] = now;
    }
  }
  for (const int i : model.pinned_indices) {
    state.position[i] = model.initial_positions[i];
    state.previous_position[i] = model.initial_positions[i];
  }
}

void verlet_velocities(const Model& model, const State& state, std::span<Vec3> out) {
  const double inverse_dt = 1.0 / model.dt;
  for (std::size_t i = 0; i < state.position.size(); ++i) {
    out[i] = (state.position[i] - state.previous_position[i]) * inverse_dt;
  }
}

}  // namespace mycloth
