// Integrator xpbd: one step is one XPBD substep (Macklin, Storey, Lu, Terdiman,
// Chentanez, Jeschke, Müller, "Small Steps in Physics Simulation", SCA 2019, Algorithm 1):
//   v = keep v,   x* = x + dt v + dt^2 g,   x_prev = x   (keep: the damping law, per step),
// then Gauss-Seidel passes over one distance constraint C = |x_a - x_b| - L per
// force-carrying spring, with compliance alpha = 1/k (Macklin, Müller, Chentanez, "XPBD:
// position-based simulation of compliant constrained dynamics", MIG 2016, eqs. 18, 17):
//   delta_lambda = (-C - alpha_tilde lambda) / (w_a + w_b + alpha_tilde),
//   alpha_tilde = alpha / dt^2,   x_a += w_a delta_lambda n,   x_b -= w_b delta_lambda n,
// n = (x_a - x_b) / |x_a - x_b|. As dt -> 0 this is the force-based Hooke springs; for
// one linear constraint a projection is exactly a backward Euler step of its spring.
// The velocity v = (x - x_prev) / dt comes later, after collisions and the cap
// (update_velocities, integrate.cpp).
#include <cassert>
#include <cmath>
#include <cstdint>
#include <vector>

#include "mycloth/mycloth.h"

namespace mycloth {

// Read-only: the constraints in the model's spring order, grouped by their vertex a.
struct XpbdSetup {
  // One force-carrying spring with at least one free end.
  struct Constraint {
    double rest_length;  // m
    // w_a / (w_a + w_b + alpha_tilde) and the same for b (dimensionless): each end's
    // share of the correction, precomputed so the pass divides only by |d|.
    double share_a;
    double share_b;
    std::int32_t b;  // vertex index
  };
  // What the later passes need to carry the multipliers (iterations > 1 only).
  struct Compliance {
    double alpha_tilde;          // 1/kg: 1 / (k dt^2)
    double inverse_denominator;  // 1 / (w_a + w_b + alpha_tilde)
  };
  // Consecutive constraints sharing vertex a (CS184's order gives each vertex up to six
  // in a row): x_a stays in registers across them, which shortens the serial chain.
  struct Group {
    std::int32_t a;    // vertex index
    std::int32_t end;  // one past its last constraint; it begins at the previous end
  };
  std::vector<Constraint> constraints;
  std::vector<Compliance> compliance;  // parallel to constraints
  std::vector<Group> groups;
};

// Mutable: one Lagrange multiplier per constraint (N s^2), reset at every step. The
// first pass writes each before any is read, so State copies may share it in one thread.
struct XpbdWorkspace {
  std::vector<double> lambda;
};

std::shared_ptr<const XpbdSetup> make_xpbd_setup(const Model& model, const Options& options) {
  auto setup = std::make_shared<XpbdSetup>();
  const double dt2 = options.dt * options.dt;
  for (const clothcmp::Spring& s : model.springs) {
    const double k = model.stiffness(s);
    const double wa = model.inverse_mass[s.a], wb = model.inverse_mass[s.b];
    // No force, or nothing can move: the constraint would change nothing.
    if (!(k > 0.0) || (wa == 0.0 && wb == 0.0)) continue;
    assert(s.a != s.b);
    const double alpha_tilde = 1.0 / (k * dt2);
    const double inverse_denominator = 1.0 / (wa + wb + alpha_tilde);
    setup->constraints.push_back(
        {s.rest_length, wa * inverse_denominator, wb * inverse_denominator, s.b});
    setup->compliance.push_back({alpha_tilde, inverse_denominator});
    if (setup->groups.empty() || setup->groups.back().a != s.a) {
      setup->groups.push_back({s.a, 0});
    }
    setup->groups.back().end = static_cast<std::int32_t>(setup->constraints.size());
  }
  return setup;
}

namespace {

// x = x + dt v + dt^2 g after v = keep v, x_prev = x. Branch-free so it vectorises;
// pinned vertices are put back afterwards.
void predict(const Model& model, const Setup& setup, State& state) {
  const double keep = setup.velocity_keep;
  const double dt = setup.dt;
  const double dt2 = setup.dt * setup.dt;
  const double gravity_step[3] = {model.gravity.x() * dt2, model.gravity.y() * dt2,
                                  model.gravity.z() * dt2};
  const int n = static_cast<int>(state.position.size());
  double* __restrict x = state.position.data()->data();
  double* __restrict previous = state.previous_position.data()->data();
  double* __restrict v = state.velocity.data()->data();
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const int t = 3 * i + axis;
      const double now = x[t];
      v[t] = keep * v[t];
      x[t] = now + dt * v[t] + gravity_step[axis];
      previous[t] = now;
    }
  }
  hold_pins(model, state);
}

// One Gauss-Seidel pass over every constraint in order. With kUseLambda the multipliers
// of the earlier passes enter (first pass: lambda = 0); with kStoreLambda they are
// updated. Returns the index of the first constraint whose length is zero or not a
// number (its direction is undefined), or -1.
//
// Per constraint, with d = x_a - x_b and L' = L - alpha_tilde lambda:
//   delta_lambda / |d| = (L' / |d| - 1) / (w_a + w_b + alpha_tilde),
// so x_a += (share_a L' / |d| - share_a) d and x_b -= (share_b L' / |d| - share_b) d.
// In the model's order the pass is one serial chain (each constraint reads the x_a or
// x_b its predecessor wrote), so it costs the latency of a sqrt, a division and a few
// adds per constraint: this form puts one subtraction between the division and d.
template <bool kUseLambda, bool kStoreLambda>
int solve_pass(const XpbdSetup& xpbd, double* __restrict x, double* __restrict lambda) {
  const XpbdSetup::Constraint* __restrict constraint = xpbd.constraints.data();
  const XpbdSetup::Compliance* __restrict compliance = xpbd.compliance.data();
  int j = 0;
  for (const XpbdSetup::Group& group : xpbd.groups) {
    double* xa = x + 3 * group.a;
    double ax = xa[0], ay = xa[1], az = xa[2];
    for (; j < group.end; ++j) {
      const XpbdSetup::Constraint& c = constraint[j];
      double* xb = x + 3 * c.b;
      const double dx = ax - xb[0], dy = ay - xb[1], dz = az - xb[2];
      const double length2 = dx * dx + dy * dy + dz * dz;
      if (!(length2 > 0.0)) return j;
      const double length = std::sqrt(length2);
      double rest = c.rest_length;
      if constexpr (kUseLambda) rest -= compliance[j].alpha_tilde * lambda[j];
      if constexpr (kStoreLambda) {
        const double delta = (rest - length) * compliance[j].inverse_denominator;
        if constexpr (kUseLambda) {
          lambda[j] += delta;
        } else {
          lambda[j] = delta;  // the reset multiplier plus this pass's change
        }
      }
      const double sa = (c.share_a * rest) / length - c.share_a;
      const double sb = (c.share_b * rest) / length - c.share_b;
      ax += sa * dx;
      ay += sa * dy;
      az += sa * dz;
      xb[0] -= sb * dx;
      xb[1] -= sb * dy;
      xb[2] -= sb * dz;
    }
    xa[0] = ax;
    xa[1] = ay;
    xa[2] = az;
  }
  return -1;
}

// Runs the passes; returns the first bad constraint as solve_pass does.
int solve(const XpbdSetup& xpbd, int iterations, double* x, double* lambda) {
  if (iterations <= 0) return -1;
  if (iterations == 1) return solve_pass<false, false>(xpbd, x, lambda);
  int bad = solve_pass<false, true>(xpbd, x, lambda);
  for (int pass = 1; bad < 0 && pass + 1 < iterations; ++pass) {
    bad = solve_pass<true, true>(xpbd, x, lambda);
  }
  // The last pass's multipliers would not be read again.
  return bad < 0 ? solve_pass<true, false>(xpbd, x, lambda) : bad;
}

// The vertex a of constraint j (for failure reports).
int vertex_a(const XpbdSetup& xpbd, int j) {
  for (const XpbdSetup::Group& group : xpbd.groups) {
    if (j < group.end) return group.a;
  }
  return -1;
}

}  // namespace

void integrate_xpbd(const Model& model, const Setup& setup, State& state) {
  if (!setup.xpbd) {
    state.failure =
        clothcmp::Failure::at(state.time, -1, "xpbd: the setup was not made for xpbd", "solver");
    return;
  }
  if (state.velocity.size() != state.position.size()) {
    state.failure =
        clothcmp::Failure::at(state.time, -1, "xpbd: the state was not made for xpbd", "solver");
    return;
  }
  const XpbdSetup& xpbd = *setup.xpbd;
  if (!state.xpbd) state.xpbd = std::make_shared<XpbdWorkspace>();
  std::vector<double>& lambda = state.xpbd->lambda;
  // Sized once; only iterations > 1 read it, and the first pass resets it.
  if (lambda.size() != xpbd.constraints.size()) lambda.assign(xpbd.constraints.size(), 0.0);

  predict(model, setup, state);
  const int bad =
      solve(xpbd, setup.options.xpbd_iterations, state.position.data()->data(), lambda.data());
  if (bad >= 0) {
    const int a = vertex_a(xpbd, bad);
    const Vec3 d = state.position[a] - state.position[xpbd.constraints[bad].b];
    const bool zero = d.squaredNorm() == 0.0;
    state.failure = clothcmp::Failure::at(
        state.time, a, zero ? "xpbd: spring of zero length" : "xpbd: non-finite position",
        zero ? "solver" : "non_finite");
    return;
  }
  // Corrections of a pinned end are zero (w = 0); putting it back keeps it exact even so.
  hold_pins(model, state);
  state.predicted_position = state.position;  // same size: copies, no allocation
}

}  // namespace mycloth
