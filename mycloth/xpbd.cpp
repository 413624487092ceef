// PLACEHOLDER (being written): xpbd.
#include "mycloth/mycloth.h"

namespace mycloth {

void integrate_xpbd(const Model& model, const Setup& setup, State& state) {
  (void)model;
  (void)setup;
  state.failure = {true, state.time, -1, "xpbd is not implemented yet"};
}

}  // namespace mycloth
