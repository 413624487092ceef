#include "core/step_bound.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <vector>

namespace clothcmp {

double gershgorin_omega_max(const Model& model) {
  const int n = model.vertex_count();
  // Per vertex: the diagonal of the spring Laplacian, and the sum of its off-diagonal
  // magnitudes over free neighbours, in N/m.
  std::vector<double> diagonal(n, 0.0), off_diagonal(n, 0.0);
  for (const Spring& s : model.springs) {
    const double k = model.stiffness(s);
    diagonal[s.a] += k;
    diagonal[s.b] += k;
    if (!model.pinned[s.b]) off_diagonal[s.a] += k;
    if (!model.pinned[s.a]) off_diagonal[s.b] += k;
  }
  double omega2 = 0.0;  // rad^2/s^2
  for (int i = 0; i < n; ++i) {
    if (model.pinned[i]) continue;
    assert(model.mass[i] > 0.0);
    omega2 = std::max(omega2, (diagonal[i] + off_diagonal[i]) / model.mass[i]);
  }
  return std::sqrt(omega2);
}

double explicit_step_bound(const Model& model) {
  const double omega = gershgorin_omega_max(model);
  return omega > 0.0 ? 2.0 / omega : std::numeric_limits<double>::infinity();
}

}  // namespace clothcmp
