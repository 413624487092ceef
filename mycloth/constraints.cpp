// Stage 5: deformation limit (Provot 1995, "Deformation constraints in a mass-spring
// model to describe rigid cloth behavior"). A spring longer than max_ratio x rest is
// shortened to that length: each end moves half the excess, or the free end all of it
// when the other is pinned. Springs are visited in CS184's creation order, every kind
// whether or not its force is enabled, each correction seeing the previous ones.
#include <cmath>

#include "mycloth/mycloth.h"

namespace mycloth {

void limit_deformation(const Model& model, double max_ratio, State& state) {
  // Squared lengths below the squared limit by more than rounding cannot be over the
  // limit, so most springs skip the square root; CS184's test |d| > max decides the rest.
  constexpr double kSafelyInside = 1.0 - 1e-12;
  std::vector<Vec3>& x = state.position;
  for (const clothcmp::Spring& s : model.springs) {
    const Vec3 d = x[s.a] - x[s.b];
    const double max_length = max_ratio * s.rest_length;
    const double length2 = d.squaredNorm();
    if (length2 < kSafelyInside * (max_length * max_length)) continue;
    const double length = std::sqrt(length2);
    if (!(length > max_length)) continue;
    const bool a_pinned = model.pinned[s.a], b_pinned = model.pinned[s.b];
    if (a_pinned && b_pinned) continue;
    const Vec3 correction = (length - max_length) * (d / length);
    if (a_pinned) {
      x[s.b] += correction;
    } else if (b_pinned) {
      x[s.a] -= correction;
    } else {
      x[s.a] -= 0.5 * correction;
      x[s.b] += 0.5 * correction;
    }
  }
}

}  // namespace mycloth
