// PLACEHOLDER (being written): implicit_euler.
#include "mycloth/mycloth.h"

namespace mycloth {

void integrate_implicit_euler(const Model& model, const Setup& setup, State& state) {
  (void)model;
  (void)setup;
  state.failure = {true, state.time, -1, "implicit_euler is not implemented yet"};
}

}  // namespace mycloth
