// Stage 1: forces. Gravity on every point, then Hooke springs of the enabled kinds
// (CS184 Cloth::simulate, "compute total force acting on each point mass"):
//   F_a = -k (|d| - L) d/|d|,  F_b = -F_a,  d = x_a - x_b.
// The stage sums the same terms as CS184 but grouped by grid direction instead of
// vertex by vertex, so totals agree with CS184's to rounding, not bit for bit.
#include "mycloth/mycloth.h"

#include <cmath>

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

// Spring forces g = c d of `count` springs, d = a - b, in structure-of-arrays form.
void row_spring_forces(const double* __restrict ax, const double* __restrict ay,
                       const double* __restrict az, const double* __restrict bx,
                       const double* __restrict by, const double* __restrict bz,
                       const double* __restrict rest, double k, int count,
                       double* __restrict gx, double* __restrict gy, double* __restrict gz) {
  for (int j = 0; j < count; ++j) {
    const double dx = ax[j] - bx[j], dy = ay[j] - by[j], dz = az[j] - bz[j];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double c = k * (length - rest[j]) / length;
    gx[j] = c * dx;
    gy[j] = c * dy;
    gz[j] = c * dz;
  }
}

// One row of a batch: points first..first+count-1, partners `offset` before each.
void add_row_forces(const ForceBatch& batch, const double* rest, int first, int count,
                    State& state) {
  const int o = batch.offset;
  const double* x = state.soa_position[0].data() + first;
  const double* y = state.soa_position[1].data() + first;
  const double* z = state.soa_position[2].data() + first;
  row_spring_forces(x, y, z, x - o, y - o, z - o, rest, batch.stiffness, count,
                    state.row_force[0].data(), state.row_force[1].data(),
                    state.row_force[2].data());
  for (int axis = 0; axis < 3; ++axis) {
    double* __restrict f = state.force[axis].data();
    const double* __restrict g = state.row_force[axis].data();
    for (int j = 0; j < count; ++j) f[first + j] -= g[j];
    for (int j = 0; j < count; ++j) f[first + j - o] += g[j];
  }
}

}  // namespace

void accumulate_forces(const Model& model, const Setup& setup, State& state) {
  const std::size_t n = state.position.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      state.soa_position[axis][i] = state.position[i][axis];
      state.force[axis][i] = model.mass[i] * model.gravity[axis];
    }
  }
  for (const ForceBatch& batch : setup.force_batches) {
    const int count = batch.x_end - batch.x_begin;
    const double* rest = batch.rest_length.data();
    for (int y = batch.y_begin; y < model.nh; ++y, rest += count) {
      add_row_forces(batch, rest, model.index(batch.x_begin, y), count, state);
    }
  }
}

}  // namespace mycloth
