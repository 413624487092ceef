#include "compare/solvers.h"

#include <stdexcept>

#include "bullet_ref/bullet_ref.h"
#include "mycloth/mycloth.h"

namespace clothcmp {

const std::vector<std::string>& solver_names() {
  static const std::vector<std::string> names = {"mycloth", "bullet-classic",
                                                 "bullet-deformable"};
  return names;
}

std::unique_ptr<Solver> make_solver(std::string_view name, const Model& model,
                                    const SceneDef& scene) {
  if (name == "mycloth") return mycloth::make_solver(model, mycloth::options_from(scene));
  if (name == "bullet-classic") {
    return bullet_ref::make_solver(bullet_ref::Path::classic, model, scene);
  }
  if (name == "bullet-deformable") {
    return bullet_ref::make_solver(bullet_ref::Path::deformable, model, scene);
  }
  std::string known;
  for (const std::string& n : solver_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown solver \"" + std::string(name) + "\"; expected one of " +
                              known);
}

}  // namespace clothcmp
