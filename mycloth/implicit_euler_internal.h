#pragma once
// What implicit_euler.cpp and implicit_euler_linear.cpp share: the run's read-only setup,
// the step's workspace, and the small planar-vector helpers both use.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <array>
#include <cstdint>
#include <vector>

#include "mycloth/mycloth.h"

namespace mycloth {

// A symmetric 3x3 block as six arrays (one entry per vertex): xx, xy, xz, yy, yz, zz.
constexpr int kBlock = 6;
using Blocks = std::array<std::vector<double>, kBlock>;
// A spring's block K = w w^T + beta I as four arrays: wx, wy, wz, beta.
constexpr int kSpring = 4;
using SpringBlocks = std::array<std::vector<double>, kSpring>;

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// Read-only data of implicit_euler, built once per run.
//
// Every per-vertex vector is planar: component c of vertex i at padding + c * stride + i,
// stride = n + padding, with `padding` zeros (the largest spring offset) before, between
// and after the components. The spring (a, a - offset) of a grid direction then reads
// x[a] and x[a - offset] from contiguous arrays, vectorised, with no bounds checks.
struct ImplicitEulerSetup {
  int n = 0;                              // vertices
  int padding = 0, stride = 0, size = 0;  // planar layout; size = 3 stride + padding
  int chunk = 512;                        // vertices per chunk of the matrix-free product
  double dt = 0.0;                        // s
  double drag_dt = 0.0;                   // c dt = -ln(velocity keep per step)
  double newton_target = 0.0;             // kg m/s: Newton stops when |r| <= this
  // One grid direction of springs (a ForceBatch of the force stage): the spring
  // (a, a - offset) for every vertex a where stiffness[a] > 0.
  struct Direction {
    int offset = 0;
    std::vector<double> stiffness;    // N/m, per vertex a < n + padding, 0 where no spring
    std::vector<double> rest_length;  // m, per vertex, 1 where no spring
  };
  std::vector<Direction> directions;
  std::vector<double> mass;          // kg, planar (0 in the padding)
  std::vector<double> free;          // planar: 1 on a free vertex's components, else 0
  std::vector<double> inertia_mass;  // kg, per vertex: (1 + c dt) m, J's mass term
  std::vector<std::int32_t> pinned;  // pinned vertex indices
  // Cholesky only: the pattern of J's lower triangle over the unknowns 3i + c, and where
  // each block goes in it. Per vertex i and column c of its diagonal block: the value
  // index of entry (3i + c, 3i + c).
  SparseMatrix pattern;
  std::vector<std::array<std::int32_t, 3>> diagonal_columns;
  // Per direction and vertex a (spring a, b = a - offset): value index of entry
  // (3a, 3b + c), -1 where there is no spring or an end is pinned.
  std::vector<std::vector<std::array<std::int32_t, 3>>> coupling_columns;
};

// Buffers of implicit_euler, sized on the first step and reused; pure scratch (a step's
// result depends only on the State's positions and velocities). Vectors are planar.
struct ImplicitEulerWorkspace {
  std::vector<double> x;                         // m, positions at the start of the step
  std::vector<double> target;                    // m/s, v + dt g
  std::vector<double> u, trial_u;                // m/s, new velocities
  std::vector<double> y, trial_y;                // m, x + dt u
  std::vector<double> force;                     // N, spring forces at y (evaluate's scratch)
  std::vector<double> residual, trial_residual;  // kg m/s, r(u)
  std::vector<double> delta;                     // m/s, Newton step
  std::vector<double> product;                   // one direction's spring forces, planar
  std::vector<double> chunk_product;             // one chunk's spring products, 3 (chunk + padding)
  std::vector<double> energy;                    // J, per vertex: one direction's spring energies
  // Per direction: dt^2 times the Hessian block of spring (a, a - offset) as
  // w w^T + beta I, per vertex a < n + padding, 0 where there is no spring.
  std::vector<SpringBlocks> blocks, trial_blocks;
  Blocks diagonal_inverse;                     // per vertex: the inverse of J's diagonal block
  Blocks chunk_diagonal;                       // one chunk's diagonal blocks less their mass term
  std::vector<double> cg_r, cg_z, cg_p, cg_q;  // conjugate gradient vectors
  // contact_in_solve: this step's contacts.
  struct Contact {
    int vertex = 0;
    Vec3 normal = Vec3::Zero();  // unit, out of the collider
    double normal_velocity = 0;  // m/s, u . normal held by the solve
    double keep = 1;             // the collider's friction rule, as collide.cpp
    double normal_residual = 0;  // kg m/s, r . normal at the last evaluation
  };
  std::vector<Contact> contacts;
  // Cholesky only.
  SparseMatrix matrix;
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> cholesky;
  bool cholesky_analysed = false;
  Eigen::VectorXd rhs, solution;  // over the unknowns 3i + c
};

// The index of component c of vertex i in a planar vector.
inline int planar(const ImplicitEulerSetup& ie, int i, int c) {
  return ie.padding + c * ie.stride + i;
}

// Sum of term(t) over t in [0, n) in a fixed order: kLanes partial sums, added at the
// end. Deterministic, and it vectorises without reassociation.
template <class Term>
inline double lane_sum(int n, Term term) {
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

inline double dot(const std::vector<double>& a, const std::vector<double>& b) {
  const double* __restrict pa = a.data();
  const double* __restrict pb = b.data();
  return lane_sum(static_cast<int>(a.size()), [&](int t) { return pa[t] * pb[t]; });
}

// Removes from planar v its component along each contact's normal (S v).
void filter_contacts(const ImplicitEulerSetup& ie,
                     const std::vector<ImplicitEulerWorkspace::Contact>& contacts, double* v);

// Per vertex, the inverse of J's diagonal block, for the preconditioner.
void invert_diagonal(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w);
// Solves J delta = w.cg_r by preconditioned conjugate gradient, filtered by the contacts,
// until the residual is at most `stop`; the iterations used, or -1 on a breakdown.
int conjugate_gradient(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, double stop,
                       int max_iterations, std::vector<double>& delta);
// Solves the assembled J w.solution = w.rhs by sparse Cholesky; false when it fails.
bool cholesky_solve(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w);

}  // namespace mycloth
