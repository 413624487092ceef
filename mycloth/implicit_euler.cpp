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
// With Options::contact_in_solve a vertex touching a sphere or a plane at the start of the
// step, or about to pass into one, keeps its tangential freedom only (the filter with
// S = I - n n^T): its normal velocity is held at the one that ends the step on the
// surface, so the solve's springs see the contact instead of the colliders undoing the
// solve afterwards. A contact that could only be held by pulling the vertex onto the
// surface (the residual's normal component, the constraint force, negative) is released
// and the solve goes on.
//
// Linear solver. Measured on the 3 s sphere drape (50 x 50, dt = 1/90 s, ks = 5000 N/m,
// one thread), median CPU time per step with the conjugate gradient solved to a relative
// residual of 0.1 / 1e-6: this matrix-free conjugate gradient with block Jacobi
// 1.6 / 8.0 ms (28 / 176 iterations per step), with plain Jacobi 2.0 / 9.5 ms (40 / 226);
// Eigen's ConjugateGradient on the assembled J with Jacobi 9.2 / 40 ms, with
// IncompleteCholesky 74 / 115 ms; Eigen's SimplicialLDLT 290 ms. The default
// (LinearSolver::conjugate_gradient) is the first: the product reads four numbers per
// spring where an assembled J holds 36, the 3x3 blocks precondition the anisotropic
// springs better than their diagonals, and a factorisation per Newton iteration costs
// more than all the iterations it saves. LinearSolver::cholesky is the assembled
// SimplicialLDLT, a reference.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "mycloth/mycloth.h"

namespace mycloth {
namespace {

// A symmetric 3x3 block as six arrays (one entry per vertex): xx, xy, xz, yy, yz, zz.
constexpr int kBlock = 6;
using Blocks = std::array<std::vector<double>, kBlock>;
// A spring's block K = w w^T + beta I as four arrays: wx, wy, wz, beta.
constexpr int kSpring = 4;
using SpringBlocks = std::array<std::vector<double>, kSpring>;

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

}  // namespace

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

namespace {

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

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  const double* __restrict pa = a.data();
  const double* __restrict pb = b.data();
  return lane_sum(static_cast<int>(a.size()), [&](int t) { return pa[t] * pb[t]; });
}

// The springs (j, j - offset) for j < count, planar (x, y, z arrays `stride` apart, x
// zero-padded before): with d = x_j - x_{j-offset}, the Hooke force g_j =
// k (|d| - L) d / |d| (as forces.cpp), the energy 1/2 k (|d| - L)^2, and dt^2 times the
// Hessian block made positive semi-definite:
//   K = s [n n^T + t (I - n n^T)] = s [(1 - t) n n^T + t I],  s = dt^2 k,  n = d / |d|,
// t = max(0, 1 - L/|d|). K's eigenvalues are s (along n) and s t (twice, across): a
// compressed spring's negative transverse term is dropped. K is stored as w w^T + beta I,
// w = sqrt(s (1 - t)) n, beta = s t: four numbers instead of six for the products.
// Where there is no spring k = 0, so everything is 0 (|d| is kept from 0 so that 0/0
// cannot appear; a real spring of zero length then exerts no force instead of NaN).
void spring_terms(const double* __restrict x, int stride, int offset, const double* __restrict k,
                  const double* __restrict rest, double dt2, int count, double* __restrict g,
                  double* __restrict energy, double* __restrict wx, double* __restrict wy,
                  double* __restrict wz, double* __restrict beta) {
  const double* __restrict xx = x;
  const double* __restrict xy = x + stride;
  const double* __restrict xz = x + 2 * stride;
  double* __restrict gx = g;
  double* __restrict gy = g + stride;
  double* __restrict gz = g + 2 * stride;
  for (int j = 0; j < count; ++j) {
    const double dx = xx[j] - xx[j - offset];
    const double dy = xy[j] - xy[j - offset];
    const double dz = xz[j] - xz[j - offset];
    const double length =
        std::max(std::sqrt(dx * dx + dy * dy + dz * dz), std::numeric_limits<double>::min());
    const double inverse = 1.0 / length;
    const double stretch = length - rest[j];
    const double c = k[j] * stretch * inverse;
    gx[j] = c * dx;
    gy[j] = c * dy;
    gz[j] = c * dz;
    energy[j] = 0.5 * k[j] * stretch * stretch;
    const double t = std::max(0.0, 1.0 - rest[j] * inverse);
    const double s = dt2 * k[j];
    const double scale = std::sqrt(s * (1.0 - t)) * inverse;
    wx[j] = scale * dx;
    wy[j] = scale * dy;
    wz[j] = scale * dz;
    beta[j] = s * t;
  }
}

// f_j += g_{j+offset} - g_j for `count` entries of one component: spring j pulls j by
// -g_j, spring j + offset (whose other end is j) by +g_{j+offset}.
void spring_forces(const double* __restrict g, int offset, int count, double* __restrict f) {
  for (int j = 0; j < count; ++j) f[j] += g[j + offset] - g[j];
}

// y = x + dt u over n doubles.
void advance(const double* __restrict x, const double* __restrict u, double dt, int n,
             double* __restrict y) {
  for (int t = 0; t < n; ++t) y[t] = x[t] + dt * u[t];
}

// The component of planar v at the contact's vertex along its normal.
double normal_part(const ImplicitEulerSetup& ie, const ImplicitEulerWorkspace::Contact& contact,
                   const double* v) {
  const double* a = v + ie.padding + contact.vertex;
  return contact.normal.x() * a[0] + contact.normal.y() * a[ie.stride] +
         contact.normal.z() * a[2 * ie.stride];
}

// Adds `amount` times the contact's normal to planar v at its vertex.
void add_along_normal(const ImplicitEulerSetup& ie, const ImplicitEulerWorkspace::Contact& contact,
                      double amount, double* v) {
  for (int c = 0; c < 3; ++c) {
    v[ie.padding + c * ie.stride + contact.vertex] += amount * contact.normal[c];
  }
}

// Removes from planar v its component along each contact's normal (S v).
void filter_contacts(const ImplicitEulerSetup& ie,
                     const std::vector<ImplicitEulerWorkspace::Contact>& contacts, double* v) {
  for (const ImplicitEulerWorkspace::Contact& contact : contacts) {
    add_along_normal(ie, contact, -normal_part(ie, contact, v), v);
  }
}

struct Evaluation {
  double potential = 0.0;       // J, Phi(u) less its constant
  double residual_norm2 = 0.0;  // (kg m/s)^2, |r(u)|^2 over the free degrees of freedom
};

// At new velocity u: positions y = x + dt u, spring forces and Hessian blocks, residual
// r(u) and Phi(u). u is zero on pinned vertices and in the padding, so y = x there.
Evaluation evaluate(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w,
                    const std::vector<double>& u, std::vector<double>& y,
                    std::vector<double>& residual, std::vector<SpringBlocks>& blocks) {
  std::vector<double>& force = w.force;
  const int n = ie.n, stride = ie.stride, first = ie.padding;
  const double dt = ie.dt;
  advance(w.x.data(), u.data(), dt, ie.size, y.data());
  std::fill(force.begin(), force.end(), 0.0);
  Evaluation e;
  for (std::size_t d = 0; d < ie.directions.size(); ++d) {
    const ImplicitEulerSetup::Direction& direction = ie.directions[d];
    SpringBlocks& K = blocks[d];
    spring_terms(y.data() + first, stride, direction.offset, direction.stiffness.data(),
                 direction.rest_length.data(), dt * dt, n, w.product.data() + first,
                 w.energy.data(), K[0].data(), K[1].data(), K[2].data(), K[3].data());
    for (int c = 0; c < 3; ++c) {
      spring_forces(w.product.data() + first + c * stride, direction.offset, n,
                    force.data() + first + c * stride);
    }
    const double* energy = w.energy.data();
    e.potential += lane_sum(n, [&](int j) { return energy[j]; });
  }
  const double inertia = 1.0 + ie.drag_dt;
  const double* __restrict m = ie.mass.data();
  const double* __restrict free = ie.free.data();
  const double* __restrict target = w.target.data();
  const double* __restrict pu = u.data();
  const double* __restrict f = force.data();
  double* __restrict r = residual.data();
  e.residual_norm2 = lane_sum(ie.size, [&](int t) {
    r[t] = free[t] * (m[t] * (inertia * pu[t] - target[t]) - dt * f[t]);
    return r[t] * r[t];
  });
  e.potential +=
      lane_sum(ie.size, [&](int t) { return m[t] * pu[t] * (0.5 * inertia * pu[t] - target[t]); });
  if (w.contacts.empty()) return e;
  // The residual in the filter's range, after keeping each contact's normal part.
  for (ImplicitEulerWorkspace::Contact& contact : w.contacts) {
    contact.normal_residual = normal_part(ie, contact, r);
  }
  filter_contacts(ie, w.contacts, r);
  e.residual_norm2 = dot(residual, residual);
  return e;
}

// contact_in_solve: the free vertices that touch or are inside a sphere, or whose step at
// their current velocity would take them into it or across a plane (to within the plane's
// offset); one contact per vertex, the first collider in CS184's order. The held normal
// velocity ends the step on the surface (its offset from a plane).
void find_contacts(const Model& model, const Setup& setup, const State& state,
                   std::vector<ImplicitEulerWorkspace::Contact>& contacts) {
  contacts.clear();
  const double dt = setup.dt;
  for (int i = 0; i < model.vertex_count(); ++i) {
    if (model.pinned[i]) continue;
    const Vec3& x = state.position[i];
    const Vec3 ahead = x + dt * state.velocity[i];
    bool found = false;
    for (std::size_t s = 0; s < model.spheres.size() && !found; ++s) {
      const clothcmp::SphereDef& sphere = model.spheres[s];
      const Vec3 offset = x - sphere.origin;
      const double distance = offset.norm();
      if (!(distance > 0.0)) continue;
      if (distance > sphere.radius && (ahead - sphere.origin).norm() >= sphere.radius) continue;
      contacts.push_back(
          {i, offset / distance, (sphere.radius - distance) / dt, setup.sphere_keep[s], 0.0});
      found = true;
    }
    for (std::size_t p = 0; p < model.planes.size() && !found; ++p) {
      const clothcmp::PlaneDef& plane = model.planes[p];
      const double height = plane.normal.dot(x - plane.point);
      const Vec3 normal = height < 0.0 ? Vec3(-plane.normal) : Vec3(plane.normal);
      const double gap = normal.dot(x - plane.point);
      if (gap > kPlaneSurfaceOffset && normal.dot(ahead - plane.point) >= kPlaneSurfaceOffset)
        continue;
      contacts.push_back({i, normal, (kPlaneSurfaceOffset - gap) / dt, setup.plane_keep[p], 0.0});
      found = true;
    }
  }
}

// Drops the contacts whose constraint force pulls (normal residual < 0); true if any.
bool release_pulling_contacts(std::vector<ImplicitEulerWorkspace::Contact>& contacts) {
  const std::size_t before = contacts.size();
  std::erase_if(contacts, [](const ImplicitEulerWorkspace::Contact& contact) {
    return contact.normal_residual < 0.0;
  });
  return contacts.size() != before;
}

// d += K_j + K_{j+offset} for j < count (blocks of the springs (j, j - offset) and
// (j + offset, j), both ending at j); K = w w^T + beta I.
void add_both_ends(const double* __restrict wx, const double* __restrict wy,
                   const double* __restrict wz, const double* __restrict beta, int offset,
                   int count, double* __restrict xx, double* __restrict xy, double* __restrict xz,
                   double* __restrict yy, double* __restrict yz, double* __restrict zz) {
  for (int j = 0; j < count; ++j) {
    const int k = j + offset;
    xx[j] += (wx[j] * wx[j] + beta[j]) + (wx[k] * wx[k] + beta[k]);
    xy[j] += wx[j] * wy[j] + wx[k] * wy[k];
    xz[j] += wx[j] * wz[j] + wx[k] * wz[k];
    yy[j] += (wy[j] * wy[j] + beta[j]) + (wy[k] * wy[k] + beta[k]);
    yz[j] += wy[j] * wz[j] + wy[k] * wz[k];
    zz[j] += (wz[j] * wz[j] + beta[j]) + (wz[k] * wz[k] + beta[k]);
  }
}

// The inverses of the blocks D_j + m_j I, by cofactors; each is symmetric positive
// definite (m_j > 0, D_j positive semi-definite).
void invert_blocks(const double* __restrict xx, const double* __restrict xy,
                   const double* __restrict xz, const double* __restrict yy,
                   const double* __restrict yz, const double* __restrict zz,
                   const double* __restrict mass, int count, double* __restrict ixx,
                   double* __restrict ixy, double* __restrict ixz, double* __restrict iyy,
                   double* __restrict iyz, double* __restrict izz) {
  for (int j = 0; j < count; ++j) {
    const double a = xx[j] + mass[j], b = xy[j], c = xz[j];
    const double d = yy[j] + mass[j], e = yz[j], f = zz[j] + mass[j];
    const double c00 = d * f - e * e, c01 = c * e - b * f, c02 = b * e - c * d;
    const double inverse_det = 1.0 / (a * c00 + b * c01 + c * c02);
    ixx[j] = c00 * inverse_det;
    ixy[j] = c01 * inverse_det;
    ixz[j] = c02 * inverse_det;
    iyy[j] = (a * f - c * c) * inverse_det;
    iyz[j] = (b * c - a * e) * inverse_det;
    izz[j] = (a * d - b * b) * inverse_det;
  }
}

// The inverses of J's diagonal blocks (1 + c dt) m I + sum of the blocks of the springs
// at the vertex, chunk by chunk so that the sums stay in the L1 cache.
void invert_diagonal(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w) {
  Blocks& D = w.chunk_diagonal;
  Blocks& inverse = w.diagonal_inverse;
  for (int begin = 0; begin < ie.n; begin += ie.chunk) {
    const int count = std::min(ie.chunk, ie.n - begin);
    for (auto& d : D) std::fill(d.begin(), d.begin() + count, 0.0);
    for (std::size_t d = 0; d < ie.directions.size(); ++d) {
      const SpringBlocks& K = w.blocks[d];
      add_both_ends(K[0].data() + begin, K[1].data() + begin, K[2].data() + begin,
                    K[3].data() + begin, ie.directions[d].offset, count, D[0].data(), D[1].data(),
                    D[2].data(), D[3].data(), D[4].data(), D[5].data());
    }
    invert_blocks(D[0].data(), D[1].data(), D[2].data(), D[3].data(), D[4].data(), D[5].data(),
                  ie.inertia_mass.data() + begin, count, inverse[0].data() + begin,
                  inverse[1].data() + begin, inverse[2].data() + begin, inverse[3].data() + begin,
                  inverse[4].data() + begin, inverse[5].data() + begin);
  }
}

// g_j = K_j (p_j - p_{j-offset}) = w_j (w_j . d_j) + beta_j d_j for j < count (planar x,
// y, z arrays: p `stride` apart, g `g_stride` apart).
void spring_products(const double* __restrict p, int stride, int offset,
                     const double* __restrict wx, const double* __restrict wy,
                     const double* __restrict wz, const double* __restrict beta, int count,
                     int g_stride, double* __restrict g) {
  const double* __restrict px = p;
  const double* __restrict py = p + stride;
  const double* __restrict pz = p + 2 * stride;
  double* __restrict gx = g;
  double* __restrict gy = g + g_stride;
  double* __restrict gz = g + 2 * g_stride;
  for (int j = 0; j < count; ++j) {
    const double dx = px[j] - px[j - offset];
    const double dy = py[j] - py[j - offset];
    const double dz = pz[j] - pz[j - offset];
    const double wd = wx[j] * dx + wy[j] * dy + wz[j] * dz;
    gx[j] = wx[j] * wd + beta[j] * dx;
    gy[j] = wy[j] * wd + beta[j] * dy;
    gz[j] = wz[j] * wd + beta[j] * dz;
  }
}

// q_j += g_j - g_{j+offset} for `count` entries of one component: the spring j adds its
// product, the spring j + offset (whose other end is j) subtracts its own.
void spring_sums(const double* __restrict g, int offset, int count, double* __restrict q) {
  for (int j = 0; j < count; ++j) q[j] += g[j] - g[j + offset];
}

// q[c stride + j] = m[j] p[c stride + j] for the three components of `count` vertices.
void mass_terms(const double* __restrict m, const double* __restrict p, int stride, int count,
                double* __restrict q) {
  for (int c = 0; c < 3; ++c) {
    for (int j = 0; j < count; ++j) q[c * stride + j] = m[j] * p[c * stride + j];
  }
}

// q = J p without assembling J, in chunks of vertices so that the chunk's products stay
// in the L1 cache: per direction, g over the chunk and `offset` beyond it, then
// q += g_j - g_{j+offset}. p is zero on pinned vertices; q is zeroed there (their rows
// are removed).
void apply(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, const double* p, double* q) {
  const int stride = ie.stride, g_stride = ie.chunk + ie.padding;
  double* g = w.chunk_product.data();
  for (int begin = 0; begin < ie.n; begin += ie.chunk) {
    const int count = std::min(ie.chunk, ie.n - begin);
    const double* pc = p + ie.padding + begin;
    double* qc = q + ie.padding + begin;
    mass_terms(ie.inertia_mass.data() + begin, pc, stride, count, qc);
    for (std::size_t d = 0; d < ie.directions.size(); ++d) {
      const int offset = ie.directions[d].offset;
      const SpringBlocks& K = w.blocks[d];
      spring_products(pc, stride, offset, K[0].data() + begin, K[1].data() + begin,
                      K[2].data() + begin, K[3].data() + begin, count + offset, g_stride, g);
      for (int c = 0; c < 3; ++c) spring_sums(g + c * g_stride, offset, count, qc + c * stride);
    }
  }
  for (const int i : ie.pinned) {
    for (int c = 0; c < 3; ++c) q[ie.padding + c * stride + i] = 0.0;
  }
  filter_contacts(ie, w.contacts, q);
}

// z = D r for planar r, z (x, y, z arrays `stride` apart), D symmetric 3x3 blocks.
void block_products(const double* __restrict xx, const double* __restrict xy,
                    const double* __restrict xz, const double* __restrict yy,
                    const double* __restrict yz, const double* __restrict zz,
                    const double* __restrict r, int stride, int count, double* __restrict z) {
  const double* __restrict rx = r;
  const double* __restrict ry = r + stride;
  const double* __restrict rz = r + 2 * stride;
  double* __restrict zx = z;
  double* __restrict zy = z + stride;
  double* __restrict zw = z + 2 * stride;
  for (int j = 0; j < count; ++j) {
    zx[j] = xx[j] * rx[j] + xy[j] * ry[j] + xz[j] * rz[j];
    zy[j] = xy[j] * rx[j] + yy[j] * ry[j] + yz[j] * rz[j];
    zw[j] = xz[j] * rx[j] + yz[j] * ry[j] + zz[j] * rz[j];
  }
}

// z = D^-1 r, D J's diagonal blocks (block Jacobi); returns r . z.
double precondition(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w,
                    const std::vector<double>& r, std::vector<double>& z) {
  const Blocks& D = w.diagonal_inverse;
  block_products(D[0].data(), D[1].data(), D[2].data(), D[3].data(), D[4].data(), D[5].data(),
                 r.data() + ie.padding, ie.stride, ie.n, z.data() + ie.padding);
  // r is filtered, so r . S z = r . z: the conjugate gradient stays in the filter's range.
  filter_contacts(ie, w.contacts, z.data());
  return dot(r, z);
}

// Preconditioned conjugate gradient on J x = b, from x = 0 (so x is a descent direction
// of Phi wherever it stops), until |J x - b| <= stop. b is w.cg_r on entry, zero on
// pinned vertices; every vector's padding is zero and stays zero. Returns the
// iterations, or -1 on breakdown.
int conjugate_gradient(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w, double stop,
                       int max_iterations, std::vector<double>& x) {
  const int size = ie.size;
  double* __restrict px = x.data();
  double* __restrict r = w.cg_r.data();
  double* __restrict p = w.cg_p.data();
  const double* __restrict z = w.cg_z.data();
  const double* __restrict q = w.cg_q.data();
  std::fill(x.begin(), x.end(), 0.0);
  const double stop2 = stop * stop;
  if (dot(w.cg_r, w.cg_r) <= stop2) return 0;
  double rz = precondition(ie, w, w.cg_r, w.cg_z);
  std::copy(w.cg_z.begin(), w.cg_z.end(), w.cg_p.begin());
  int iterations = 0;
  while (iterations < max_iterations) {
    apply(ie, w, p, w.cg_q.data());
    const double pq = dot(w.cg_p, w.cg_q);
    if (!(pq > 0.0) || !std::isfinite(pq)) return -1;  // J is positive definite
    const double alpha = rz / pq;
    ++iterations;
    const double rr = lane_sum(size, [&](int t) {
      px[t] += alpha * p[t];
      r[t] -= alpha * q[t];
      return r[t] * r[t];
    });
    if (!std::isfinite(rr)) return -1;
    if (rr <= stop2) break;
    const double rz_next = precondition(ie, w, w.cg_r, w.cg_z);
    const double beta = rz_next / rz;
    rz = rz_next;
    for (int t = 0; t < size; ++t) p[t] = z[t] + beta * p[t];
  }
  return iterations;
}

// J's lower triangle assembled into w.matrix over the unknowns 3i + c.
void assemble(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w) {
  double* values = w.matrix.valuePtr();
  std::fill(values, values + w.matrix.nonZeros(), 0.0);
  for (int i = 0; i < ie.n; ++i) {
    const std::array<std::int32_t, 3>& col = ie.diagonal_columns[i];
    double D[3][3] = {{ie.inertia_mass[i], 0.0, 0.0},
                      {0.0, ie.inertia_mass[i], 0.0},
                      {0.0, 0.0, ie.inertia_mass[i]}};
    if (ie.free[ie.padding + i] != 0.0) {
      for (std::size_t d = 0; d < ie.directions.size(); ++d) {
        const SpringBlocks& K = w.blocks[d];
        for (const int a : {i, i + ie.directions[d].offset}) {
          const double k[3] = {K[0][a], K[1][a], K[2][a]};
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) D[r][c] += k[r] * k[c] + (r == c ? K[3][a] : 0.0);
          }
        }
      }
    }
    // Column c holds rows c..2 from col[c].
    for (int c = 0; c < 3; ++c) {
      for (int r = c; r < 3; ++r) values[col[c] + r - c] = D[r][c];
    }
  }
  for (std::size_t d = 0; d < ie.directions.size(); ++d) {
    const auto& columns = ie.coupling_columns[d];
    const SpringBlocks& K = w.blocks[d];
    for (int a = 0; a < ie.n; ++a) {
      if (columns[a][0] < 0) continue;
      const double k[3] = {K[0][a], K[1][a], K[2][a]};
      // Entry (3a + r, 3b + c) of J is -K_rc.
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r)
          values[columns[a][c] + r] = -(k[r] * k[c] + (r == c ? K[3][a] : 0.0));
      }
    }
  }
}

// Sparse Cholesky (LDL^T) of J solved for w.rhs into w.solution; false on failure.
bool cholesky_solve(const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w) {
  assemble(ie, w);
  if (!w.cholesky_analysed) {
    w.cholesky.analyzePattern(w.matrix);
    w.cholesky_analysed = true;
  }
  w.cholesky.factorize(w.matrix);
  if (w.cholesky.info() != Eigen::Success) return false;
  w.solution = w.cholesky.solve(w.rhs);
  return w.cholesky.info() == Eigen::Success && w.solution.allFinite();
}

void make_workspace(const ImplicitEulerSetup& ie, State& state) {
  auto w = std::make_shared<ImplicitEulerWorkspace>();
  for (auto* buffer :
       {&w->x, &w->target, &w->u, &w->trial_u, &w->y, &w->trial_y, &w->force, &w->residual,
        &w->trial_residual, &w->delta, &w->product, &w->cg_r, &w->cg_z, &w->cg_p, &w->cg_q}) {
    buffer->assign(ie.size, 0.0);
  }
  w->energy.assign(ie.n, 0.0);
  w->chunk_product.assign(3 * static_cast<std::size_t>(ie.chunk + ie.padding), 0.0);
  w->blocks.resize(ie.directions.size());
  for (SpringBlocks& blocks : w->blocks) {
    for (auto& b : blocks) b.assign(ie.n + ie.padding, 0.0);
  }
  w->trial_blocks = w->blocks;
  for (auto& b : w->diagonal_inverse) b.assign(ie.n, 0.0);
  for (auto& b : w->chunk_diagonal) b.assign(ie.chunk, 0.0);
  if (ie.pattern.rows() > 0) w->matrix = ie.pattern;
  w->rhs.setZero(3 * ie.n);
  w->solution.setZero(3 * ie.n);
  state.implicit_euler = std::move(w);
}

// The pattern of J's lower triangle and the map of each block into it.
void make_pattern(const Model& model, ImplicitEulerSetup& ie) {
  const int n = ie.n;
  const auto coupled = [&](const ImplicitEulerSetup::Direction& direction, int a) {
    return direction.stiffness[a] > 0.0 && !model.pinned[a] && !model.pinned[a - direction.offset];
  };
  std::vector<Eigen::Triplet<double, int>> entries;
  const auto add_block = [&](int a, int b) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        if (a != b || r >= c) entries.emplace_back(3 * a + r, 3 * b + c, 0.0);
      }
    }
  };
  for (int i = 0; i < n; ++i) add_block(i, i);
  for (const ImplicitEulerSetup::Direction& direction : ie.directions) {
    for (int a = 0; a < n; ++a) {
      if (!coupled(direction, a)) continue;
      add_block(a, a - direction.offset);
    }
  }
  ie.pattern.resize(3 * n, 3 * n);
  ie.pattern.setFromTriplets(entries.begin(), entries.end());
  ie.pattern.makeCompressed();
  // Value index of entry (row, col), which exists.
  const auto value_index = [&](int row, int col) {
    const int* inner = ie.pattern.innerIndexPtr();
    const int* begin = inner + ie.pattern.outerIndexPtr()[col];
    const int* end = inner + ie.pattern.outerIndexPtr()[col + 1];
    return static_cast<std::int32_t>(std::lower_bound(begin, end, row) - inner);
  };
  ie.diagonal_columns.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      ie.diagonal_columns[i][c] = value_index(3 * i + c, 3 * i + c);
    }
  }
  for (const ImplicitEulerSetup::Direction& direction : ie.directions) {
    std::vector<std::array<std::int32_t, 3>> columns(n, {-1, -1, -1});
    for (int a = 0; a < n; ++a) {
      if (!coupled(direction, a)) continue;
      for (int c = 0; c < 3; ++c)
        columns[a][c] = value_index(3 * a, 3 * (a - direction.offset) + c);
    }
    ie.coupling_columns.push_back(std::move(columns));
  }
}

// The index of component c of vertex i in a planar vector.
int planar(const ImplicitEulerSetup& ie, int i, int c) { return ie.padding + c * ie.stride + i; }

}  // namespace

std::shared_ptr<const ImplicitEulerSetup> make_implicit_euler_setup(const Model& model,
                                                                    const Setup& forces) {
  auto ie = std::make_shared<ImplicitEulerSetup>();
  const int n = model.vertex_count();
  ie->n = n;
  ie->dt = forces.dt;
  // The force stage's batches (so that both sum the same springs) and the damping law's
  // factor come from the Setup being built.
  // Drag -c M v with exp(-c dt) = the law's factor per step (see integrate_implicit_euler).
  ie->drag_dt = -std::log(std::max(forces.velocity_keep, std::numeric_limits<double>::min()));
  for (const ForceBatch& batch : forces.force_batches) {
    ie->padding = std::max(ie->padding, batch.offset);
  }
  ie->stride = n + ie->padding;
  ie->size = 3 * ie->stride + ie->padding;
  for (const ForceBatch& batch : forces.force_batches) {
    ImplicitEulerSetup::Direction direction;
    direction.offset = batch.offset;
    direction.stiffness.assign(n + ie->padding, 0.0);
    direction.rest_length.assign(n + ie->padding, 1.0);
    const double* rest = batch.rest_length.data();
    for (int y = batch.y_begin; y < model.nh; ++y) {
      for (int x = batch.x_begin; x < batch.x_end; ++x) {
        const int a = model.index(x, y);
        direction.stiffness[a] = batch.stiffness;
        direction.rest_length[a] = *rest++;
      }
    }
    ie->directions.push_back(std::move(direction));
  }

  ie->mass.assign(ie->size, 0.0);
  ie->free.assign(ie->size, 0.0);
  ie->inertia_mass.resize(n);
  double mass2 = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      ie->mass[planar(*ie, i, c)] = model.mass[i];
      ie->free[planar(*ie, i, c)] = model.pinned[i] ? 0.0 : 1.0;
    }
    ie->inertia_mass[i] = (1.0 + ie->drag_dt) * model.mass[i];
    if (!model.pinned[i]) mass2 += model.mass[i] * model.mass[i];
  }
  ie->pinned = model.pinned_indices;
  // |M g dt| over the free vertices, the momentum gravity gives the cloth in one step: the
  // Newton target compares the residual's norm with it (both over all vertices, so it is
  // also the ratio of their root mean squares per vertex). Without gravity the target is
  // 0 and Newton always runs its maximum.
  const Options& options = forces.options;
  ie->newton_target =
      options.newton_tolerance * std::sqrt(mass2) * model.gravity.norm() * options.dt;
  if (options.linear_solver == LinearSolver::cholesky) make_pattern(model, *ie);
  return ie;
}

// Damping: the drag -c M v is part of the implicit system (the c dt M u term), not a
// factor applied after the solve. Forces and drag are then both taken at the end of the
// step, the system stays the gradient of Phi with J = (1 + c dt) M + dt^2 H (so the line
// search and the conjugate gradient apply unchanged), and the drag alone decays the
// velocity by 1 / (1 + c dt) per step, which tends to the law's exp(-c t) as dt -> 0.
// With zero damping, c = 0: plain backward Euler.
void integrate_implicit_euler(const Model& model, const Setup& setup, State& state) {
  const ImplicitEulerSetup& ie = *setup.implicit_euler;
  if (!state.implicit_euler) make_workspace(ie, state);
  ImplicitEulerWorkspace& w = *state.implicit_euler;
  const Options& options = setup.options;
  const int n = ie.n;

  // Newton starts from u = v: its first iteration is Baraff and Witkin's step.
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const int t = planar(ie, i, c);
      w.x[t] = state.position[i][c];
      w.u[t] = ie.free[t] * state.velocity[i][c];
      w.target[t] = state.velocity[i][c] + ie.dt * model.gravity[c];
    }
  }
  // A contact's normal velocity is the held one from the start; Newton's steps, filtered,
  // do not change it.
  w.contacts.clear();
  if (options.contact_in_solve) find_contacts(model, setup, state, w.contacts);
  for (const ImplicitEulerWorkspace::Contact& contact : w.contacts) {
    const double along = normal_part(ie, contact, w.u.data());
    add_along_normal(ie, contact, contact.normal_velocity - along, w.u.data());
  }
  Evaluation now = evaluate(ie, w, w.u, w.y, w.residual, w.blocks);
  const double target2 = ie.newton_target * ie.newton_target;
  // Rounds of Newton iterations after releasing contacts that pull, at most.
  constexpr int kReleaseRounds = 2;
  int release_round = 0;
  for (int iteration = 0;; ++iteration) {
    if (!std::isfinite(now.residual_norm2) || !std::isfinite(now.potential)) {
      // The first vertex whose position went non-finite, else whose residual did.
      int vertex = -1;
      for (const std::vector<double>* values : {&w.y, &w.residual}) {
        for (int i = 0; i < n && vertex < 0; ++i) {
          for (int c = 0; c < 3; ++c) {
            if (!std::isfinite((*values)[planar(ie, i, c)])) vertex = i;
          }
        }
      }
      state.failure = clothcmp::Failure::at(state.time, vertex,
                                            "implicit_euler: non-finite residual", "non_finite");
      return;
    }
    if (now.residual_norm2 <= target2 || iteration == options.newton_iterations) {
      if (release_round == kReleaseRounds || !release_pulling_contacts(w.contacts)) break;
      ++release_round;
      now = evaluate(ie, w, w.u, w.y, w.residual, w.blocks);
      iteration = -1;
      continue;
    }
    // Newton's system J delta = -r.
    int linear = 0;
    if (options.linear_solver == LinearSolver::cholesky) {
      for (int i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) w.rhs[3 * i + c] = -w.residual[planar(ie, i, c)];
      }
      if (!cholesky_solve(ie, w)) {
        state.failure = clothcmp::Failure::at(
            state.time, -1, "implicit_euler: Cholesky factorisation failed", "solver");
        return;
      }
      linear = 1;  // one direct solve
      for (int i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) w.delta[planar(ie, i, c)] = w.solution[3 * i + c];
      }
      // The assembled J is not filtered: its step is projected instead (not exact there).
      filter_contacts(ie, w.contacts, w.delta.data());
    } else {
      invert_diagonal(ie, w);
      for (int t = 0; t < ie.size; ++t) w.cg_r[t] = -w.residual[t];
      // The linear residual is the Newton residual the step leaves if J were exact:
      // solving below the Newton target is wasted work.
      const double stop =
          std::max(options.cg_tolerance * std::sqrt(now.residual_norm2), 0.5 * ie.newton_target);
      linear = conjugate_gradient(ie, w, stop, options.cg_iterations, w.delta);
    }
    if (linear < 0) {
      state.failure = clothcmp::Failure::at(
          state.time, -1, "implicit_euler: conjugate gradient breakdown", "solver");
      return;
    }
    state.counters.linear_iterations += linear;
    state.counters.newton_iterations += 1;
    // Backtracking: accept the first step that lowers Phi or the residual (near the
    // solution Phi's change is below its rounding, and the residual decides).
    double step = 1.0;
    Evaluation trial;
    for (int halving = 0;; ++halving) {
      for (int t = 0; t < ie.size; ++t) w.trial_u[t] = w.u[t] + step * w.delta[t];
      trial = evaluate(ie, w, w.trial_u, w.trial_y, w.trial_residual, w.trial_blocks);
      if (trial.potential <= now.potential || trial.residual_norm2 < now.residual_norm2 ||
          halving == 10) {
        break;
      }
      step *= 0.5;
    }
    std::swap(w.u, w.trial_u);
    std::swap(w.y, w.trial_y);
    std::swap(w.residual, w.trial_residual);
    std::swap(w.blocks, w.trial_blocks);
    now = trial;
  }

  state.counters.held_contacts += static_cast<std::int64_t>(w.contacts.size());
  // A vertex the solve held on a collider gets that collider's friction rule, as the
  // colliders would have given it: x + keep (y - x).
  for (const ImplicitEulerWorkspace::Contact& contact : w.contacts) {
    for (int c = 0; c < 3; ++c) {
      const int t = planar(ie, contact.vertex, c);
      w.u[t] *= contact.keep;
      w.y[t] = w.x[t] + contact.keep * (w.y[t] - w.x[t]);
    }
  }
  for (int i = 0; i < n; ++i) {
    state.previous_position[i] = state.position[i];
    for (int c = 0; c < 3; ++c) {
      const int t = planar(ie, i, c);
      state.position[i][c] = w.y[t];
      state.velocity[i][c] = w.u[t];
    }
    state.predicted_position[i] = state.position[i];
  }
  for (const int i : model.pinned_indices) {
    state.position[i] = model.initial_positions[i];
    state.previous_position[i] = model.initial_positions[i];
    state.predicted_position[i] = model.initial_positions[i];
    state.velocity[i] = Vec3::Zero();
  }
}

}  // namespace mycloth
