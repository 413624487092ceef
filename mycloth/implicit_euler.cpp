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
// The linear solvers are in implicit_euler_linear.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "mycloth/implicit_euler_internal.h"

namespace mycloth {
namespace {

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

}  // namespace

// Removes from planar v its component along each contact's normal (S v).
void filter_contacts(const ImplicitEulerSetup& ie,
                     const std::vector<ImplicitEulerWorkspace::Contact>& contacts, double* v) {
  for (const ImplicitEulerWorkspace::Contact& contact : contacts) {
    add_along_normal(ie, contact, -normal_part(ie, contact, v), v);
  }
}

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

namespace {

// Loads the step's start into the workspace; Newton starts from u = v, so its first
// iteration is Baraff and Witkin's step. A contact's normal velocity is the held one
// from the start; Newton's steps, filtered, do not change it.
void start_step(const Model& model, const Setup& setup, const State& state,
                ImplicitEulerWorkspace& w) {
  const ImplicitEulerSetup& ie = *setup.implicit_euler;
  for (int i = 0; i < ie.n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const int t = planar(ie, i, c);
      w.x[t] = state.position[i][c];
      w.u[t] = ie.free[t] * state.velocity[i][c];
      w.target[t] = state.velocity[i][c] + ie.dt * model.gravity[c];
    }
  }
  w.contacts.clear();
  if (setup.options.contact_in_solve) find_contacts(model, setup, state, w.contacts);
  for (const ImplicitEulerWorkspace::Contact& contact : w.contacts) {
    const double along = normal_part(ie, contact, w.u.data());
    add_along_normal(ie, contact, contact.normal_velocity - along, w.u.data());
  }
}

// The first vertex whose position went non-finite, else whose residual did; -1 if none.
int first_non_finite_vertex(const ImplicitEulerSetup& ie, const ImplicitEulerWorkspace& w) {
  for (const std::vector<double>* values : {&w.y, &w.residual}) {
    for (int i = 0; i < ie.n; ++i) {
      for (int c = 0; c < 3; ++c) {
        if (!std::isfinite((*values)[planar(ie, i, c)])) return i;
      }
    }
  }
  return -1;
}

// Newton's direction: solves J delta = -r into w.delta. The linear iterations used (1
// for a direct solve), or a failure.
int newton_direction(const ImplicitEulerSetup& ie, const Options& options, const Evaluation& now,
                     ImplicitEulerWorkspace& w, State& state) {
  const int n = ie.n;
  int linear = 0;
  if (options.linear_solver == LinearSolver::cholesky) {
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) w.rhs[3 * i + c] = -w.residual[planar(ie, i, c)];
    }
    if (!cholesky_solve(ie, w)) {
      state.failure = clothcmp::Failure::at(
          state.time, -1, "implicit_euler: Cholesky factorisation failed", "solver");
      return -1;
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
    state.failure = clothcmp::Failure::at(state.time, -1,
                                          "implicit_euler: conjugate gradient breakdown", "solver");
  }
  return linear;
}

// Backtracking along w.delta: takes the first step that lowers Phi or the residual (near
// the solution Phi's change is below its rounding, and the residual decides), and makes
// it the current iterate.
Evaluation line_search(const ImplicitEulerSetup& ie, const Evaluation& now,
                       ImplicitEulerWorkspace& w) {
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
  return trial;
}

// Writes the solve's u and y back to the state. A vertex the solve held on a collider
// gets that collider's friction rule, as the colliders would have given it:
// x + keep (y - x).
void finish_step(const Model& model, const ImplicitEulerSetup& ie, ImplicitEulerWorkspace& w,
                 State& state) {
  state.counters.held_contacts += static_cast<std::int64_t>(w.contacts.size());
  for (const ImplicitEulerWorkspace::Contact& contact : w.contacts) {
    for (int c = 0; c < 3; ++c) {
      const int t = planar(ie, contact.vertex, c);
      w.u[t] *= contact.keep;
      w.y[t] = w.x[t] + contact.keep * (w.y[t] - w.x[t]);
    }
  }
  for (int i = 0; i < ie.n; ++i) {
    state.previous_position[i] = state.position[i];
    for (int c = 0; c < 3; ++c) {
      const int t = planar(ie, i, c);
      state.position[i][c] = w.y[t];
      state.velocity[i][c] = w.u[t];
    }
    state.predicted_position[i] = state.position[i];
  }
  hold_pins(model, state);
}

}  // namespace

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

  start_step(model, setup, state, w);
  Evaluation now = evaluate(ie, w, w.u, w.y, w.residual, w.blocks);
  const double target2 = ie.newton_target * ie.newton_target;
  // Rounds of Newton iterations after releasing contacts that pull, at most.
  constexpr int kReleaseRounds = 2;
  int release_round = 0;
  for (int iteration = 0;; ++iteration) {
    if (!std::isfinite(now.residual_norm2) || !std::isfinite(now.potential)) {
      state.failure = clothcmp::Failure::at(state.time, first_non_finite_vertex(ie, w),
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
    const int linear = newton_direction(ie, options, now, w, state);
    if (linear < 0) return;
    state.counters.linear_iterations += linear;
    state.counters.newton_iterations += 1;
    now = line_search(ie, now, w);
  }
  finish_step(model, ie, w, state);
}

}  // namespace mycloth
