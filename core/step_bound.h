#pragma once
// The explicit stability bound of the spring system (docs/stability.md): an explicit integrator of
// x'' = -M^-1 K x is stable only for dt < 2 / omega_max, omega_max^2 the largest eigenvalue of M^-1
// K. Pure functions of the Model.
// The bound covers the linear spring system alone: a step above it blows up, but a step under it
// is not thereby stable. Contact, CS184's deformation cap and large strain are not in it, and can
// set a lower limit (a heavy cloth pinned at two corners: Gershgorin 5.2 ms, stable only to
// 1.54 ms by the strain rule). No output calls a step under it safe; `stability --max-step`
// measures the real limit and names the rule that set it.
#include <string>

#include "core/model.h"

namespace clothcmp {

// An upper bound on omega_max (rad/s) from Gershgorin's circle theorem:
//   omega_max^2 <= max over free vertices i of (1 / m_i) (sum of k over the springs at i
//                  + sum of k over those of them whose other end is free).
// A pinned neighbour adds only its diagonal term: one free mass on one spring to a pin gives
// exactly k / m, a free pair on one spring exactly 2 k / m. Disabled spring kinds count 0.
// Why it holds: a spring's Hessian is k n n^T + k (1 - L0 / L) (I - n n^T) <= k I for any
// length L > 0 (n n^T at rest, where L = L0), so M^-1 K is bounded by the weighted graph
// Laplacian of the springs over the free vertices (times I), whose rows Gershgorin bounds.
// The bound therefore holds in every configuration, not only at rest. 0 without springs.
double gershgorin_omega_max(const Model& model);

// 2 / gershgorin_omega_max (s); +inf when omega_max is 0. The bound of undamped Verlet
// (Stormer) and of symplectic Euler on a linear spring. CS184's Verlet with per-step damping d
// (x+ = x + (1 - d)(x - x-) + a dt^2, d = damping / 100) has the characteristic polynomial
// z^2 - (2 - d - w^2 dt^2) z + (1 - d) of each mode w; both roots lie in the unit circle
// (Jury: |c| < 1, |b| < 1 + c with b = -(2 - d - w^2 dt^2), c = 1 - d) exactly when
// w^2 dt^2 < 4 - 2 d, so its bound is sqrt(4 - 2 d) / w: at CS184's d = 0.002 that is
// sqrt(3.996) / 2 = 0.9995 of 2 / w, within 0.1 %.
double explicit_step_bound(const Model& model);

// What the bound covers, in the words every output that shows it uses.
inline constexpr const char* kStepBoundScope =
    "2 / omega_max with omega_max from Gershgorin's estimate of the springs: the stability bound "
    "of the linear spring system alone; contact, CS184's deformation cap and large strain are not "
    "in it and can set a lower limit, so a step under it is not proven stable";

// The one warning of a run whose step `dt` (s) is above `bound` (s), said by `method` (an
// integrator's name), ending with `remedy` ("use a smaller step or implicit_euler").
std::string step_above_bound_warning(const std::string& method, double dt, double bound,
                                     const std::string& remedy);

}  // namespace clothcmp
