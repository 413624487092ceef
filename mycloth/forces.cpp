// Stage 1: forces. Gravity on every point, then Hooke springs of the enabled kinds
// (CS184 Cloth::simulate, "compute total force acting on each point mass"):
//   F_a = -k (|d| - L) d/|d|,  F_b = -F_a,  d = x_a - x_b.
// The stage sums the same terms as CS184 but grouped by grid direction instead of
// vertex by vertex, so totals agree with CS184's to rounding, not bit for bit.
#include <cmath>

#include "mycloth/mycloth.h"

namespace mycloth {

void add_spring_forces(const Model& model, std::span<const Vec3> position,
                       std::span<Vec3> force) {
  for (const clothcmp::Spring& s : model.springs) {
    const double k = model.stiffness(s);
    if (k == 0.0) continue;
    const Vec3 d = position[s.a] - position[s.b];
    const double length = d.norm();
    const Vec3 f = (k * (length - s.rest_length) / length) * d;
    force[s.a] -= f;
    force[s.b] += f;
  }
}

namespace {

// Forces g_j = c_j d_j of `count` springs with d_j = a_j - b_j. Points are packed xyz
// triples (Vec3 arrays seen as doubles); the compiler vectorises these strided loads.
void row_spring_forces(const double* __restrict a, const double* __restrict b,
                       const double* __restrict rest, double k, int count,
                       double* __restrict g) {
  for (int j = 0; j < count; ++j) {
    const double dx = a[3 * j] - b[3 * j];
    const double dy = a[3 * j + 1] - b[3 * j + 1];
    const double dz = a[3 * j + 2] - b[3 * j + 2];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double c = k * (length - rest[j]) / length;
    g[3 * j] = c * dx;
    g[3 * j + 1] = c * dy;
    g[3 * j + 2] = c * dz;
  }
}

// f[t] -= g[t] and f[t] += g[t] over n doubles.
void subtract(double* __restrict f, const double* __restrict g, int n) {
  for (int t = 0; t < n; ++t) f[t] -= g[t];
}
void add(double* __restrict f, const double* __restrict g, int n) {
  for (int t = 0; t < n; ++t) f[t] += g[t];
}

}  // namespace

void accumulate_forces(const Model& model, const Setup& setup, State& state) {
  const std::size_t n = state.position.size();
  for (std::size_t i = 0; i < n; ++i) state.force[i] = model.mass[i] * model.gravity;

  const double* x = state.position.data()->data();
  double* f = state.force.data()->data();
  double* g = state.row_force.data()->data();
  for (const ForceBatch& batch : setup.force_batches) {
    const int count = batch.x_end - batch.x_begin;
    const double* rest = batch.rest_length.data();
    for (int y = batch.y_begin; y < model.nh; ++y, rest += count) {
      // The row's points start at vertex `first`; their partners `offset` before.
      const int first = model.index(batch.x_begin, y);
      row_spring_forces(x + 3 * first, x + 3 * (first - batch.offset), rest,
                        batch.stiffness, count, g);
      subtract(f + 3 * first, g, 3 * count);
      add(f + 3 * (first - batch.offset), g, 3 * count);
    }
  }
}

}  // namespace mycloth
