// Stage 6: check. Numeric trouble is recorded in the state (time, vertex, reason) and
// stops the run; it is never a crash.
#include <bit>
#include <cmath>
#include <cstdint>

#include "mycloth/mycloth.h"

namespace mycloth {

bool check_finite(const Model& model, State& state) {
  (void)model;
  // A double is NaN or infinite when all its exponent bits are set. Testing the bits
  // with integer operations lets the loop vectorise; the slow search runs only on failure.
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ull;
  const double* x = state.position.data()->data();
  const std::size_t count = 3 * state.position.size();
  bool any_bad = false;
  for (std::size_t t = 0; t < count; ++t) {
    any_bad |= (std::bit_cast<std::uint64_t>(x[t]) & kExponent) == kExponent;
  }
  if (!any_bad) return true;
  for (std::size_t i = 0; i < state.position.size(); ++i) {
    if (!state.position[i].allFinite()) {
      state.failure = {true, state.time, static_cast<int>(i), "non-finite position"};
      break;
    }
  }
  return false;
}

}  // namespace mycloth
