// Stage 6: check. Numeric trouble is recorded in the state (time, vertex, reason) and
// stops the run; it is never a crash.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "mycloth/mycloth.h"

namespace mycloth {

bool check_finite(const Model& model, State& state) {
  (void)model;
  // A double is NaN or infinite when all its exponent bits are set, i.e. when its
  // inverted exponent bits are all zero. An integer min over them vectorises; the slow
  // search runs only on failure.
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ull;
  const double* x = state.position.data()->data();
  const std::size_t count = 3 * state.position.size();
  std::uint64_t smallest = kExponent;
  for (std::size_t t = 0; t < count; ++t) {
    smallest = std::min(smallest, ~std::bit_cast<std::uint64_t>(x[t]) & kExponent);
  }
  if (smallest != 0) return true;
  for (std::size_t i = 0; i < state.position.size(); ++i) {
    if (!state.position[i].allFinite()) {
      state.failure = clothcmp::Failure::at(state.time, static_cast<int>(i), "non-finite position",
                                            "non_finite");
      break;
    }
  }
  return false;
}

}  // namespace mycloth
