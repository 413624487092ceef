// Stage 1: forces. Gravity on every point, then Hooke springs of the enabled kinds
// (CS184 Cloth::simulate, "compute total force acting on each point mass").
#include "mycloth/mycloth.h"

namespace mycloth {

void add_spring_forces(const Model& model, std::span<const Vec3> position,
                       std::span<Vec3> force) {
  for (const clothcmp::Spring& s : model.springs) {
    const double k = model.stiffness(s);
    if (k == 0.0) continue;
    const Vec3 d = position[s.a] - position[s.b];
    const double length = d.norm();
    // F_a = -k (|d| - L) d/|d|; F_b = -F_a.
    const Vec3 f = (k * (length - s.rest_length) / length) * d;
    force[s.a] -= f;
    force[s.b] += f;
  }
}

void accumulate_forces(const Model& model, State& state) {
  const std::size_t n = state.position.size();
  for (std::size_t i = 0; i < n; ++i) state.force[i] = model.mass[i] * model.gravity;
  add_spring_forces(model, state.position, state.force);
}

}  // namespace mycloth
