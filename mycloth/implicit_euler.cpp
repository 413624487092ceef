// PLACEHOLDER (being written): implicit_euler.
#include "mycloth/mycloth.h"

namespace mycloth {

struct ImplicitEulerSetup {};
struct ImplicitEulerWorkspace {};

std::shared_ptr<const ImplicitEulerSetup> make_implicit_euler_setup(const Model& model, const Options& options) {
  (void)model;
  (void)options;
  return std::make_shared<const ImplicitEulerSetup>();
}

void integrate_implicit_euler(const Model& model, const Setup& setup, State& state) {
  (void)model;
  (void)setup;
  state.failure = {true, state.time, -1, "implicit_euler is not implemented yet"};
}

}  // namespace mycloth
