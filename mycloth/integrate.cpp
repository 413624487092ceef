// Stage 2 of verlet: Verlet with CS184's damping,
//   x_new = x + keep (x - x_prev) + a dt^2,   a = F / m,
// where keep is the damping law's velocity factor per step (1 - d/100 for CS184's).
// Pinned points do not move. Also the velocity bookkeeping every integrator shares.
#include <algorithm>

#include "mycloth/mycloth.h"

namespace mycloth {

void integrate_verlet(const Model& model, const Setup& setup, State& state) {
  const double keep = setup.velocity_keep;
  const double dt2 = setup.dt * setup.dt;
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

void update_velocities(const Model& model, const Setup& setup, State& state) {
  (void)model;
  const double inverse_dt = 1.0 / setup.dt;
  const std::size_t n = state.position.size();
  const bool every_vertex = setup.options.integrator == Integrator::xpbd;
  for (std::size_t i = 0; i < n; ++i) {
    if (every_vertex || state.position[i] != state.predicted_position[i]) {
      state.velocity[i] = (state.position[i] - state.previous_position[i]) * inverse_dt;
    }
  }
}

void velocities(const Setup& setup, const State& state, std::span<Vec3> out) {
  if (!state.velocity.empty()) {
    std::copy(state.velocity.begin(), state.velocity.end(), out.begin());
    return;
  }
  const double inverse_dt = 1.0 / setup.dt;
  for (std::size_t i = 0; i < state.position.size(); ++i) {
    out[i] = (state.position[i] - state.previous_position[i]) * inverse_dt;
  }
}

}  // namespace mycloth
