// Stage 2 of implicit_euler: backward Euler on the mass-spring energy (Baraff and Witkin
// 1998, "Large steps in cloth simulation", section 3, eq. 4), with the drag -c M v:
//   u = v + dt M^-1 (M g + f(x + dt u) - c M u),   x_new = x + dt u,   v_new = u.
// The new velocity u minimises the incremental potential (Gast et al. 2015, "Optimization
// integrator for large time steps", eq. 3, with the drag added):
//   Phi(u) = 1/2 (1 + c dt) u^T M u - u^T M (v + dt g) + V(x + dt u),
// whose gradient is the residual r(u) = (1 + c dt) M u - M v - dt (M g + f(x + dt u)), in
// momentum units (kg m/s). Newton's method solves r = 0 with
//   J = (1 + c dt) M + dt^2 H,
// H the springs' Hessian with each spring's block made positive semi-definite, and a
// backtracking line search on Phi. Its first iteration from u = v is Baraff and Witkin's
// one linearised step (eq. 6); further iterations converge to the backward Euler step.
// Pinned vertices have no degrees of freedom: u = 0 there and their rows hold only the
// mass (Baraff and Witkin's filter, section 5.3, with S = 0).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "mycloth/mycloth.h"

#ifndef IE_VARIANT
#define IE_VARIANT 0
#endif

namespace mycloth {
namespace {

// A symmetric 3x3 block as six numbers: xx, xy, xz, yy, yz, zz.
constexpr int kBlock = 6;

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

}  // namespace

// Read-only data of implicit_euler, built once per run.
struct ImplicitEulerSetup {
  int n = 0;                          // vertices
  double dt = 0.0;                    // s
  double drag_dt = 0.0;               // c dt = -ln(velocity keep per step), dimensionless
  double newton_target = 0.0;         // kg m/s: stop when |r| <= this
  std::vector<ForceBatch> batches;    // the force stage's springs, by grid direction
  std::vector<double> dof_mass;       // kg, per degree of freedom (3n)
  std::vector<double> dof_free;       // 1 for a free vertex's degrees of freedom, else 0 (3n)
  std::vector<std::int32_t> pinned;   // pinned vertex indices
  int nw = 0, nh = 0;
  // Cholesky (and assembled CG): the pattern of J, and where each block goes in it.
  SparseMatrix pattern;
  // Per vertex and column c of its diagonal block: value index of entry (3i, 3i + c).
  std::vector<std::array<std::int32_t, 3>> diagonal_columns;
  // Per batch and spring (a, b = a - offset): value index of entry (3a, 3b + c) of the
  // lower triangle, or -1 when a or b is pinned (no coupling).
  std::vector<std::vector<std::array<std::int32_t, 3>>> coupling_columns;
  // Full storage (both triangles) for the assembled CG experiments: entry (3b, 3a + c).
  std::vector<std::vector<std::array<std::int32_t, 3>>> coupling_columns_upper;
  std::vector<std::array<std::int32_t, 3>> diagonal_columns_upper_unused;
};

// Buffers of implicit_euler, sized on the first step and reused; pure scratch (a step's
// result depends only on the State's positions and velocities).
struct ImplicitEulerWorkspace {
  // Per degree of freedom (3n): velocities (m/s), positions (m), forces (N), momenta.
  std::vector<double> target, u, trial_u, y, trial_y, force, trial_force, residual, trial_residual;
  std::vector<double> delta, cg_r, cg_z, cg_p, cg_q;
  std::array<std::vector<double>, kBlock> diagonal;          // per vertex: J's diagonal block
  std::array<std::vector<double>, kBlock> diagonal_inverse;  // per vertex: its inverse
  // Per batch: dt^2 times each spring's Hessian block, six arrays of its springs.
  std::vector<std::array<std::vector<double>, kBlock>> blocks;
  std::vector<double> row;         // 3 nw: one row's spring terms
  std::vector<double> row_energy;  // nw: one row's spring energies
  SparseMatrix matrix;
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> cholesky;
  bool cholesky_analysed = false;
#if IE_VARIANT == 2
  Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper,
                           Eigen::DiagonalPreconditioner<double>>
      eigen_cg;
#elif IE_VARIANT == 3
  Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper,
                           Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::AMDOrdering<int>>>
      eigen_cg;
#endif
  bool eigen_analysed = false;
  Eigen::VectorXd rhs, solution;
};

namespace {

bool full_storage() { return IE_VARIANT == 2 || IE_VARIANT == 3; }

// Sum of term(t) over t in [0, n) in a fixed order: kLanes partial sums, added at the
// end. Deterministic, and it vectorises without reassociation.
template <class Term>
double lane_sum(int n, Term term) {
  constexpr int kLanes = 32;
  double partial[kLanes] = {};
  int t = 0;
  for (; t + kLanes <= n; t += kLanes) {
    for (int l = 0; l < kLanes; ++l) partial[l] += term(t + l);
  }
  for (int l = 0; t < n; ++t, ++l) partial[l] += term(t);
  double sum = 0.0;
  for (const double p : partial) sum += p;
  return sum;
}

// f[t] += g[t] and f[t] -= g[t] over n doubles.
void add(double* __restrict f, const double* __restrict g, int n) {
  for (int t = 0; t < n; ++t) f[t] += g[t];
}
void subtract(double* __restrict f, const double* __restrict g, int n) {
  for (int t = 0; t < n; ++t) f[t] -= g[t];
}

// Hooke forces g_j = c_j d_j of `count` springs with d_j = a_j - b_j (as forces.cpp),
// and their energies 1/2 k (|d_j| - L_j)^2.
void row_forces(const double* __restrict a, const double* __restrict b,
                const double* __restrict rest, double k, int count, double* __restrict g,
                double* __restrict energy) {
  for (int j = 0; j < count; ++j) {
    const double dx = a[3 * j] - b[3 * j];
    const double dy = a[3 * j + 1] - b[3 * j + 1];
    const double dz = a[3 * j + 2] - b[3 * j + 2];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double stretch = length - rest[j];
    const double c = k * stretch / length;
    g[3 * j] = c * dx;
    g[3 * j + 1] = c * dy;
    g[3 * j + 2] = c * dz;
    energy[j] = 0.5 * k * stretch * stretch;
  }
}

// dt^2 times the Hessian block of `count` springs, made positive semi-definite:
//   K = s [n n^T + t (I - n n^T)] = s [(1 - t) n n^T + t I],  s = dt^2 k,  n = d / |d|,
// with t = max(0, 1 - L/|d|). K's eigenvalues are s (along n) and s t (across): a
// compressed spring's negative transverse term is dropped.
void row_blocks(const double* __restrict a, const double* __restrict b,
                const double* __restrict rest, double s, int count,
                std::array<double* __restrict, kBlock> K) {
  for (int j = 0; j < count; ++j) {
    const double dx = a[3 * j] - b[3 * j];
    const double dy = a[3 * j + 1] - b[3 * j + 1];
    const double dz = a[3 * j + 2] - b[3 * j + 2];
    const double length2 = dx * dx + dy * dy + dz * dz;
    const double length = std::sqrt(length2);
    const double t = std::max(0.0, 1.0 - rest[j] / length);
    const double along = s * (1.0 - t) / length2;  // s (1 - t) n n^T = along d d^T
    const double across = s * t;
    K[0][j] = along * dx * dx + across;
    K[1][j] = along * dx * dy;
    K[2][j] = along * dx * dz;
    K[3][j] = along * dy * dy + across;
    K[4][j] = along * dy * dz;
    K[5][j] = along * dz * dz + across;
  }
}

// g_j = K_j (a_j - b_j) for `count` springs.
void row_products(const double* __restrict a, const double* __restrict b,
                  std::array<const double* __restrict, kBlock> K, int count,
                  double* __restrict g) {
  for (int j = 0; j < count; ++j) {
    const double dx = a[3 * j] - b[3 * j];
    const double dy = a[3 * j + 1] - b[3 * j + 1];
    const double dz = a[3 * j + 2] - b[3 * j + 2];
    g[3 * j] = K[0][j] * dx + K[1][j] * dy + K[2][j] * dz;
    g[3 * j + 1] = K[1][j] * dx + K[3][j] * dy + K[4][j] * dz;
    g[3 * j + 2] = K[2][j] * dx + K[4][j] * dy + K[5][j] * dz;
  }
}

// Adds the blocks K_j of `count` springs to the diagonal blocks D[first + j].
void add_blocks(std::array<double*, kBlock> D, int first,
                std::array<const double* __restrict, kBlock> K, int count) {
  for (int e = 0; e < kBlock; ++e) {
    double* __restrict d = D[e] + first;
    const double* __restrict k = K[e];
    for (int j = 0; j < count; ++j) d[j] += k[j];
  }
}

std::array<double*, kBlock> block_pointers(std::array<std::vector<double>, kBlock>& b,
                                           int offset = 0) {
  std::array<double*, kBlock> p;
  for (int e = 0; e < kBlock; ++e) p[e] = b[e].data() + offset;
  return p;
}
std::array<const double* __restrict, kBlock> const_block_pointers(
    const std::array<std::vector<double>, kBlock>& b, int offset = 0) {
  std::array<const double* __restrict, kBlock> p;
  for (int e = 0; e < kBlock; ++e) p[e] = b[e].data() + offset;
  return p;
}

int batch_count(const ForceBatch& batch, int nh) {
  return (batch.x_end - batch.x_begin) * (nh - batch.y_begin);
}

// Value index of entry (row, col) in a compressed column matrix; the entry must exist.
std::int32_t value_index(const SparseMatrix& m, int row, int col) {
  const int* begin = m.innerIndexPtr() + m.outerIndexPtr()[col];
  const int* end = m.innerIndexPtr() + m.outerIndexPtr()[col + 1];
  return static_cast<std::int32_t>(std::lower_bound(begin, end, row) - m.innerIndexPtr());
}

// Spring forces and energy at positions y: force = f(y) (N), returns V(y) (J).
double spring_forces(const ImplicitEulerSetup& ie, const double* y, double* force,
                     ImplicitEulerWorkspace& w) {
  std::fill(force, force + 3 * ie.n, 0.0);
  double energy = 0.0;
  for (const ForceBatch& batch : ie.batches) {
    const int count = batch.x_end - batch.x_begin;
    const double* rest = batch.rest_length.data();
    for (int row = batch.y_begin; row < ie.nh; ++row, rest += count) {
      const int first = row * ie.nw + batch.x_begin;
      row_forces(y + 3 * first, y + 3 * (first - batch.offset), rest, batch.stiffness, count,
                 w.row.data(), w.row_energy.data());
      subtract(force + 3 * first, w.row.data(), 3 * count);
      add(force + 3 * (first - batch.offset), w.row.data(), 3 * count);
      energy += lane_sum(count, [&](int j) { return w.row_energy[j]; });
    }
  }
  return energy;
}

struct Evaluation {
  double potential = 0.0;       // J, Phi(u) without its constant
  double residual_norm2 = 0.0;  // (kg m/s)^2, |r(u)|^2 over the free degrees of freedom
};

// At new velocity u: positions y = x + dt u, forces, residual r(u) and Phi(u).
// `target` is v + dt g per degree of freedom (m/s).
Evaluation evaluate(const ImplicitEulerSetup& ie, const double* x, const double* target,
                    const double* u, double* y, double* force, double* residual,
                    ImplicitEulerWorkspace& w) {
  const int dofs = 3 * ie.n;
  const double dt = ie.dt;
  const double inertia = 1.0 + ie.drag_dt;
  for (int t = 0; t < dofs; ++t) y[t] = x[t] + dt * u[t];
  Evaluation e;
  e.potential = spring_forces(ie, y, force, w);
  const double* m = ie.dof_mass.data();
  const double* free = ie.dof_free.data();
  e.residual_norm2 = lane_sum(dofs, [&](int t) {
    const double r = free[t] * (m[t] * (inertia * u[t] - target[t]) - dt * force[t]);
    residual[t] = r;
    return r * r;
  });
  e.potential += lane_sum(dofs, [&](int t) { return m[t] * u[t] * (0.5 * inertia * u[t] - target[t]); });
  return e;
}

// J's spring blocks at positions y, and its diagonal blocks and their inverses.
void hessian(const ImplicitEulerSetup& ie, const double* y, ImplicitEulerWorkspace& w) {
  const double inertia = 1.0 + ie.drag_dt;
  for (int e = 0; e < kBlock; ++e) std::fill(w.diagonal[e].begin(), w.diagonal[e].end(), 0.0);
  const double s = ie.dt * ie.dt;
  for (std::size_t b = 0; b < ie.batches.size(); ++b) {
    const ForceBatch& batch = ie.batches[b];
    const int count = batch.x_end - batch.x_begin;
    for (int row = batch.y_begin, j0 = 0; row < ie.nh; ++row, j0 += count) {
      const int first = row * ie.nw + batch.x_begin;
      std::array<double* __restrict, kBlock> K;
      for (int e = 0; e < kBlock; ++e) K[e] = w.blocks[b][e].data() + j0;
      row_blocks(y + 3 * first, y + 3 * (first - batch.offset), batch.rest_length.data() + j0,
                 s * batch.stiffness, count, K);
      const auto Kc = const_block_pointers(w.blocks[b], j0);
      add_blocks(block_pointers(w.diagonal), first, Kc, count);
      add_blocks(block_pointers(w.diagonal), first - batch.offset, Kc, count);
    }
  }
  for (int i = 0; i < ie.n; ++i) {
    const double mass = inertia * ie.dof_mass[3 * i];
    const double xx = w.diagonal[0][i] + mass, xy = w.diagonal[1][i], xz = w.diagonal[2][i];
    const double yy = w.diagonal[3][i] + mass, yz = w.diagonal[4][i];
    const double zz = w.diagonal[5][i] + mass;
    w.diagonal[0][i] = xx;
    w.diagonal[3][i] = yy;
    w.diagonal[5][i] = zz;
    // Inverse by cofactors; the block is symmetric positive definite (mass > 0).
    const double c00 = yy * zz - yz * yz, c01 = xz * yz - xy * zz, c02 = xy * yz - xz * yy;
    const double c11 = xx * zz - xz * xz, c12 = xy * xz - xx * yz, c22 = xx * yy - xy * xy;
    const double inverse_det = 1.0 / (xx * c00 + xy * c01 + xz * c02);
#if IE_VARIANT == 1
    w.diagonal_inverse[0][i] = 1.0 / xx;
    w.diagonal_inverse[1][i] = 0.0;
    w.diagonal_inverse[2][i] = 0.0;
    w.diagonal_inverse[3][i] = 1.0 / yy;
    w.diagonal_inverse[4][i] = 0.0;
    w.diagonal_inverse[5][i] = 1.0 / zz;
    (void)c00, (void)c01, (void)c02, (void)c11, (void)c12, (void)c22, (void)inverse_det;
#else
    w.diagonal_inverse[0][i] = c00 * inverse_det;
    w.diagonal_inverse[1][i] = c01 * inverse_det;
    w.diagonal_inverse[2][i] = c02 * inverse_det;
    w.diagonal_inverse[3][i] = c11 * inverse_det;
    w.diagonal_inverse[4][i] = c12 * inverse_det;
    w.diagonal_inverse[5][i] = c22 * inverse_det;
#endif
  }
}

// q = J p, with p zero on pinned vertices; q is zeroed there (their rows are removed).
void apply(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, const double* p, double* q) {
  const double inertia = 1.0 + ie.drag_dt;
  const double* m = ie.dof_mass.data();
  for (int t = 0; t < 3 * ie.n; ++t) q[t] = inertia * m[t] * p[t];
  for (std::size_t b = 0; b < ie.batches.size(); ++b) {
    const ForceBatch& batch = ie.batches[b];
    const int count = batch.x_end - batch.x_begin;
    for (int row = batch.y_begin, j0 = 0; row < ie.nh; ++row, j0 += count) {
      const int first = row * ie.nw + batch.x_begin;
      row_products(p + 3 * first, p + 3 * (first - batch.offset),
                   const_block_pointers(w.blocks[b], j0), count, w.row.data());
      add(q + 3 * first, w.row.data(), 3 * count);
      subtract(q + 3 * (first - batch.offset), w.row.data(), 3 * count);
    }
  }
  for (const int i : ie.pinned) q[3 * i] = q[3 * i + 1] = q[3 * i + 2] = 0.0;
}

// z = D^-1 r, D the diagonal blocks; returns r . z. r is zero on pinned vertices.
double precondition(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, const double* r,
                    double* z) {
  const auto Di = const_block_pointers(w.diagonal_inverse);
  for (int i = 0; i < ie.n; ++i) {
    const double rx = r[3 * i], ry = r[3 * i + 1], rz = r[3 * i + 2];
    z[3 * i] = Di[0][i] * rx + Di[1][i] * ry + Di[2][i] * rz;
    z[3 * i + 1] = Di[1][i] * rx + Di[3][i] * ry + Di[4][i] * rz;
    z[3 * i + 2] = Di[2][i] * rx + Di[4][i] * ry + Di[5][i] * rz;
  }
  return lane_sum(3 * ie.n, [&](int t) { return r[t] * z[t]; });
}

// Preconditioned conjugate gradient on J delta = b (b zero on pinned vertices), from
// delta = 0, so delta is a descent direction of Phi whenever it stops. Stops when
// |J delta - b| <= stop. Returns the iterations, or -1 on breakdown.
int conjugate_gradient(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, const double* b,
                       double stop, int max_iterations, double* delta) {
  const int dofs = 3 * ie.n;
  double* r = w.cg_r.data();
  double* z = w.cg_z.data();
  double* p = w.cg_p.data();
  double* q = w.cg_q.data();
  std::fill(delta, delta + dofs, 0.0);
  std::copy(b, b + dofs, r);
  const double stop2 = stop * stop;
  if (lane_sum(dofs, [&](int t) { return r[t] * r[t]; }) <= stop2) return 0;
  double rz = precondition(ie, w, r, z);
  std::copy(z, z + dofs, p);
  int iterations = 0;
  while (iterations < max_iterations) {
    apply(ie, w, p, q);
    const double pq = lane_sum(dofs, [&](int t) { return p[t] * q[t]; });
    if (!(pq > 0.0) || !std::isfinite(pq)) return -1;  // J is positive definite
    const double alpha = rz / pq;
    ++iterations;
    const double rr = lane_sum(dofs, [&](int t) {
      delta[t] += alpha * p[t];
      r[t] -= alpha * q[t];
      return r[t] * r[t];
    });
    if (!std::isfinite(rr)) return -1;
    if (rr <= stop2) break;
    const double rz_next = precondition(ie, w, r, z);
    const double beta = rz_next / rz;
    rz = rz_next;
    for (int t = 0; t < dofs; ++t) p[t] = z[t] + beta * p[t];
  }
  return iterations;
}

// J assembled into w.matrix (lower triangle, or both for full storage).
void assemble(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w) {
  double* values = w.matrix.valuePtr();
  std::fill(values, values + w.matrix.nonZeros(), 0.0);
  const bool full = full_storage();
  for (int i = 0; i < ie.n; ++i) {
    const std::array<std::int32_t, 3>& col = ie.diagonal_columns[i];
    const double inertia_mass = (1.0 + ie.drag_dt) * ie.dof_mass[3 * i];
    if (ie.dof_free[3 * i] == 0.0) {
      for (int c = 0; c < 3; ++c) values[col[c] + (full ? c : 0)] = inertia_mass;
      continue;
    }
    // Lower: column c holds rows c..2 at col[c]; full: rows 0..2 at col[c].
    const double D[3][3] = {{w.diagonal[0][i], w.diagonal[1][i], w.diagonal[2][i]},
                            {w.diagonal[1][i], w.diagonal[3][i], w.diagonal[4][i]},
                            {w.diagonal[2][i], w.diagonal[4][i], w.diagonal[5][i]}};
    for (int c = 0; c < 3; ++c) {
      for (int r = full ? 0 : c; r < 3; ++r) values[col[c] + r - (full ? 0 : c)] = D[r][c];
    }
  }
  for (std::size_t b = 0; b < ie.batches.size(); ++b) {
    const auto& columns = ie.coupling_columns[b];
    const auto K = const_block_pointers(w.blocks[b]);
    for (std::size_t j = 0; j < columns.size(); ++j) {
      if (columns[j][0] < 0) continue;
      const double B[3][3] = {{K[0][j], K[1][j], K[2][j]},
                              {K[1][j], K[3][j], K[4][j]},
                              {K[2][j], K[4][j], K[5][j]}};
      // Entry (3a + r, 3b + c) of J is -K_rc.
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) values[columns[j][c] + r] = -B[r][c];
      }
      if (full) {
        const auto& upper = ie.coupling_columns_upper[b][j];
        for (int c = 0; c < 3; ++c) {
          for (int r = 0; r < 3; ++r) values[upper[c] + r] = -B[c][r];
        }
      }
    }
  }
}

// Sparse Cholesky (LDL^T) of J, solved for delta. Returns false on failure.
bool cholesky_solve(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, const double* b,
                    double* delta) {
  assemble(ie, w);
  if (!w.cholesky_analysed) {
    w.cholesky.analyzePattern(w.matrix);
    w.cholesky_analysed = true;
  }
  w.cholesky.factorize(w.matrix);
  if (w.cholesky.info() != Eigen::Success) return false;
  w.rhs = Eigen::Map<const Eigen::VectorXd>(b, 3 * ie.n);
  w.solution = w.cholesky.solve(w.rhs);
  if (w.cholesky.info() != Eigen::Success) return false;
  std::copy(w.solution.data(), w.solution.data() + 3 * ie.n, delta);
  return true;
}

#if IE_VARIANT == 2 || IE_VARIANT == 3
int eigen_cg_solve(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, const double* b,
                   double tolerance, int max_iterations, double* delta) {
  assemble(ie, w);
  if (!w.eigen_analysed) {
    w.eigen_cg.analyzePattern(w.matrix);
    w.eigen_analysed = true;
  }
  w.eigen_cg.setMaxIterations(max_iterations);
  w.eigen_cg.setTolerance(tolerance);
  w.eigen_cg.factorize(w.matrix);
  if (w.eigen_cg.info() != Eigen::Success) return -1;
  w.rhs = Eigen::Map<const Eigen::VectorXd>(b, 3 * ie.n);
  w.solution = w.eigen_cg.solve(w.rhs);
  if (w.eigen_cg.info() == Eigen::NumericalIssue) return -1;
  std::copy(w.solution.data(), w.solution.data() + 3 * ie.n, delta);
  return static_cast<int>(w.eigen_cg.iterations());
}
#endif

void make_workspace(const ImplicitEulerSetup& ie, State& state) {
  auto w = std::make_shared<ImplicitEulerWorkspace>();
  const std::size_t dofs = 3 * static_cast<std::size_t>(ie.n);
  for (auto* buffer : {&w->target, &w->u, &w->trial_u, &w->y, &w->trial_y, &w->force, &w->trial_force,
                       &w->residual, &w->trial_residual, &w->delta, &w->cg_r, &w->cg_z,
                       &w->cg_p, &w->cg_q}) {
    buffer->assign(dofs, 0.0);
  }
  for (int e = 0; e < kBlock; ++e) {
    w->diagonal[e].assign(ie.n, 0.0);
    w->diagonal_inverse[e].assign(ie.n, 0.0);
  }
  for (const ForceBatch& batch : ie.batches) {
    std::array<std::vector<double>, kBlock> blocks;
    for (auto& b : blocks) b.assign(batch.rest_length.size(), 0.0);
    w->blocks.push_back(std::move(blocks));
  }
  w->row.assign(3 * static_cast<std::size_t>(ie.nw), 0.0);
  w->row_energy.assign(ie.nw, 0.0);
  if (ie.pattern.rows() > 0) {
    w->matrix = ie.pattern;
    w->rhs.setZero(dofs);
    w->solution.setZero(dofs);
  }
  state.implicit_euler = std::move(w);
}

}  // namespace

std::shared_ptr<const ImplicitEulerSetup> make_implicit_euler_setup(const Model& model,
                                                                    const Options& options) {
  auto ie = std::make_shared<ImplicitEulerSetup>();
  ie->n = model.vertex_count();
  ie->nw = model.nw;
  ie->nh = model.nh;
  ie->dt = options.dt;
  // The force stage's batches, so both integrate the same springs: make_setup without
  // this integrator (nor the stages it does not need) builds them.
  Options plain = options;
  plain.integrator = Integrator::symplectic_euler;
  plain.deformation_cap = false;
  const Setup forces = make_setup(model, plain);
  ie->batches = forces.force_batches;
  // Drag -c M v with exp(-c dt) = the damping law's keep factor; see the note at
  // integrate_implicit_euler.
  ie->drag_dt = -std::log(std::max(forces.velocity_keep, std::numeric_limits<double>::min()));

  const int dofs = 3 * ie->n;
  ie->dof_mass.resize(dofs);
  ie->dof_free.resize(dofs);
  double mass2 = 0.0;
  for (int i = 0; i < ie->n; ++i) {
    const bool free = !model.pinned[i];
    for (int a = 0; a < 3; ++a) {
      ie->dof_mass[3 * i + a] = model.mass[i];
      ie->dof_free[3 * i + a] = free ? 1.0 : 0.0;
    }
    if (free) mass2 += model.mass[i] * model.mass[i];
  }
  ie->pinned = model.pinned_indices;
  // |M g dt| over the free vertices: the momentum gravity gives the cloth in one step.
  ie->newton_target =
      options.newton_tolerance * std::sqrt(mass2) * model.gravity.norm() * options.dt;

  if (options.linear_solver == LinearSolver::cholesky || full_storage()) {
    const bool full = full_storage();
    std::vector<Eigen::Triplet<double, int>> entries;
    const auto add_block = [&](int a, int b) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          if (a != b || r >= c || full) entries.emplace_back(3 * a + r, 3 * b + c, 0.0);
        }
      }
    };
    for (int i = 0; i < ie->n; ++i) add_block(i, i);
    for (const ForceBatch& batch : ie->batches) {
      for (int row = batch.y_begin; row < ie->nh; ++row) {
        for (int x = batch.x_begin; x < batch.x_end; ++x) {
          const int a = row * ie->nw + x, b = a - batch.offset;
          if (model.pinned[a] || model.pinned[b]) continue;
          add_block(a, b);
          if (full) add_block(b, a);
        }
      }
    }
    ie->pattern.resize(dofs, dofs);
    ie->pattern.setFromTriplets(entries.begin(), entries.end());
    ie->pattern.makeCompressed();
    ie->diagonal_columns.resize(ie->n);
    for (int i = 0; i < ie->n; ++i) {
      for (int c = 0; c < 3; ++c) {
        ie->diagonal_columns[i][c] = value_index(ie->pattern, full ? 3 * i : 3 * i + c, 3 * i + c);
      }
    }
    for (const ForceBatch& batch : ie->batches) {
      std::vector<std::array<std::int32_t, 3>> lower, upper;
      for (int row = batch.y_begin; row < ie->nh; ++row) {
        for (int x = batch.x_begin; x < batch.x_end; ++x) {
          const int a = row * ie->nw + x, b = a - batch.offset;
          std::array<std::int32_t, 3> l{-1, -1, -1}, u{-1, -1, -1};
          if (!model.pinned[a] && !model.pinned[b]) {
            for (int c = 0; c < 3; ++c) {
              l[c] = value_index(ie->pattern, 3 * a, 3 * b + c);
              if (full) u[c] = value_index(ie->pattern, 3 * b, 3 * a + c);
            }
          }
          lower.push_back(l);
          upper.push_back(u);
        }
      }
      ie->coupling_columns.push_back(std::move(lower));
      ie->coupling_columns_upper.push_back(std::move(upper));
    }
  }
  return ie;
}

// Damping: the drag -c M v is part of the implicit system (the c dt M u term), not a
// factor applied after the solve. Then forces and drag are both taken at the end of the
// step, the system stays the gradient of Phi with J = (1 + c dt) M + dt^2 H (so the line
// search and the conjugate gradient apply unchanged), and the drag alone decays the
// velocity by 1 / (1 + c dt) per step, which tends to the law's exp(-c t) as dt -> 0.
// With zero damping, c = 0: plain backward Euler.
void integrate_implicit_euler(const Model& model, const Setup& setup, State& state) {
  const ImplicitEulerSetup& ie = *setup.implicit_euler;
  if (!state.implicit_euler) make_workspace(ie, state);
  ImplicitEulerWorkspace& w = *state.implicit_euler;
  const Options& options = setup.options;
  const int dofs = 3 * ie.n;
  const double* x = state.position.data()->data();
  const double* v = state.velocity.data()->data();
  const double* gravity = model.gravity.data();

  for (int i = 0; i < ie.n; ++i) {
    for (int a = 0; a < 3; ++a) w.target[3 * i + a] = v[3 * i + a] + ie.dt * gravity[a];
  }
  std::copy(v, v + dofs, w.u.begin());
  for (const int i : ie.pinned) w.u[3 * i] = w.u[3 * i + 1] = w.u[3 * i + 2] = 0.0;
  Evaluation now = evaluate(ie, x, w.target.data(), w.u.data(), w.y.data(), w.force.data(),
                            w.residual.data(), w);
  const double target2 = ie.newton_target * ie.newton_target;
  for (int iteration = 0; iteration < options.newton_iterations; ++iteration) {
    if (!std::isfinite(now.residual_norm2) || !std::isfinite(now.potential)) {
      int vertex = -1;
      for (int t = 0; t < dofs && vertex < 0; ++t) {
        if (!std::isfinite(w.residual[t]) || !std::isfinite(w.y[t])) vertex = t / 3;
      }
      state.failure = {true, state.time, vertex, "implicit_euler: non-finite residual"};
      return;
    }
    if (now.residual_norm2 <= target2) break;
    hessian(ie, w.y.data(), w);
    // Newton's system J delta = -r.
    for (int t = 0; t < dofs; ++t) w.trial_residual[t] = -w.residual[t];
    const double residual_norm = std::sqrt(now.residual_norm2);
    int linear = 0;
    if (options.linear_solver == LinearSolver::cholesky) {
      if (!cholesky_solve(ie, w, w.trial_residual.data(), w.delta.data())) {
        state.failure = {true, state.time, -1, "implicit_euler: Cholesky factorisation failed"};
        return;
      }
      linear = 1;
    } else {
#if IE_VARIANT == 2 || IE_VARIANT == 3
      linear = eigen_cg_solve(ie, w, w.trial_residual.data(), options.cg_tolerance,
                              options.cg_iterations, w.delta.data());
#else
      // The linear residual is the Newton residual the step would leave if J were exact:
      // solving it below the Newton target is wasted work.
      const double stop = std::max(options.cg_tolerance * residual_norm, 0.5 * ie.newton_target);
      linear = conjugate_gradient(ie, w, w.trial_residual.data(), stop, options.cg_iterations,
                                  w.delta.data());
#endif
      if (linear < 0) {
        state.failure = {true, state.time, -1, "implicit_euler: conjugate gradient breakdown"};
        return;
      }
    }
    state.counters.linear_iterations += linear;
    state.counters.newton_iterations += 1;
    // Backtracking: accept the first step that lowers Phi or the residual (near the
    // solution Phi's change is below its rounding, and the residual still decides).
    double step = 1.0;
    Evaluation trial;
    for (int halving = 0;; ++halving) {
      for (int t = 0; t < dofs; ++t) w.trial_u[t] = w.u[t] + step * w.delta[t];
      trial = evaluate(ie, x, w.target.data(), w.trial_u.data(), w.trial_y.data(),
                       w.trial_force.data(), w.trial_residual.data(), w);
      if (trial.potential <= now.potential || trial.residual_norm2 < now.residual_norm2 ||
          halving == 10) {
        break;
      }
      step *= 0.5;
    }
    std::swap(w.u, w.trial_u);
    std::swap(w.y, w.trial_y);
    std::swap(w.force, w.trial_force);
    std::swap(w.residual, w.trial_residual);
    now = trial;
  }
  if (!std::isfinite(now.residual_norm2)) {
    state.failure = {true, state.time, -1, "implicit_euler: non-finite residual"};
    return;
  }

  double* position = state.position.data()->data();
  double* previous = state.previous_position.data()->data();
  double* predicted = state.predicted_position.data()->data();
  double* velocity = state.velocity.data()->data();
  for (int t = 0; t < dofs; ++t) {
    previous[t] = position[t];
    position[t] = w.y[t];
    predicted[t] = w.y[t];
    velocity[t] = w.u[t];
  }
  for (const int i : model.pinned_indices) {
    state.position[i] = model.initial_positions[i];
    state.previous_position[i] = model.initial_positions[i];
    state.predicted_position[i] = model.initial_positions[i];
    state.velocity[i] = Vec3::Zero();
  }
}

}  // namespace mycloth
