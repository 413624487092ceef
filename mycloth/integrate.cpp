// Stage 2: Verlet with CS184's percent damping,
//   x_new = x + (1 - d/100) (x - x_prev) + a dt^2,   a = F / m.
// Pinned points do not move.
#include "mycloth/mycloth.h"

namespace mycloth {

void integrate_verlet(const Model& model, State& state) {
  const double keep = 1.0 - model.damping_percent / 100.0;
  const double dt2 = model.dt * model.dt;
  const std::size_t n = state.position.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (model.pinned[i]) continue;
    const Vec3 x = state.position[i];
    const Vec3 acceleration = state.force[i] / model.mass[i];
    state.position[i] = x + keep * (x - state.previous_position[i]) + acceleration * dt2;
    state.previous_position[i] = x;
  }
}

void verlet_velocities(const Model& model, const State& state, std::span<Vec3> out) {
  const double inverse_dt = 1.0 / model.dt;
  for (std::size_t i = 0; i < state.position.size(); ++i) {
    out[i] = (state.position[i] - state.previous_position[i]) * inverse_dt;
  }
}

}  // namespace mycloth
