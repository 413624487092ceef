// The linear solvers of implicit_euler's Newton steps (implicit_euler.cpp): the
// matrix-free product with J = (1 + c dt) M + dt^2 H, its block Jacobi preconditioner and
// the conjugate gradient (the default), and the assembled J with sparse Cholesky (a
// reference). Why the matrix-free conjugate gradient is the default: docs/integrators.md.
#include <algorithm>
#include <cmath>

#include "mycloth/implicit_euler_internal.h"

namespace mycloth {

namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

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

}  // namespace mycloth
