#include "core/step_bound.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <vector>

#include "core/text.h"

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

std::string step_above_bound_warning(const std::string& method, double dt, double bound,
                                     const std::string& remedy) {
  return format_text(
      "%s: the step %.4g s exceeds %.4g s, the explicit stability bound of the linear spring "
      "system (2 / omega_max, omega_max from Gershgorin's estimate of the springs); expect it to "
      "blow up, or %s. Under the bound contact, CS184's deformation cap and large strain can "
      "still set a lower limit (clothcmp stability --max-step measures it)",
      method.c_str(), dt, bound, remedy.c_str());
}

}  // namespace clothcmp
