// Stage 6: check. Numeric trouble is recorded in the state (time, vertex, reason) and
// stops the run; it is never a crash.
#include <cmath>

#include "mycloth/mycloth.h"

namespace mycloth {

bool check_finite(const Model& model, State& state) {
  (void)model;
  for (std::size_t i = 0; i < state.position.size(); ++i) {
    const Vec3& x = state.position[i];
    if (!(std::isfinite(x.x()) && std::isfinite(x.y()) && std::isfinite(x.z()))) {
      state.failure = {true, state.time, static_cast<int>(i), "non-finite position"};
      return false;
    }
  }
  return true;
}

}  // namespace mycloth
