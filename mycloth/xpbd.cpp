// PLACEHOLDER (being written): xpbd.
#include "mycloth/mycloth.h"

namespace mycloth {

struct XpbdSetup {};
struct XpbdWorkspace {};

std::shared_ptr<const XpbdSetup> make_xpbd_setup(const Model& model, const Options& options) {
  (void)model;
  (void)options;
  return std::make_shared<const XpbdSetup>();
}

void integrate_xpbd(const Model& model, const Setup& setup, State& state) {
  (void)model;
  (void)setup;
  state.failure = {true, state.time, -1, "xpbd is not implemented yet"};
}

}  // namespace mycloth
