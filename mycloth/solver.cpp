// mycloth behind the common Solver interface, and its construction from a scene.
#include <algorithm>

#include "mycloth/mycloth.h"

namespace mycloth {

Options options_from(const clothcmp::SceneDef& scene) {
  Options options;
  options.integrator = scene.mycloth.integrator;
  options.deformation_cap = scene.mycloth.deformation_cap;
  options.deformation_cap_ratio = scene.mycloth.deformation_cap_ratio;
  options.self_collision = scene.mycloth.self_collision;
  const double w = 3.0 * scene.cloth.width / scene.cloth.num_width_points;
  const double h = 3.0 * scene.cloth.height / scene.cloth.num_height_points;
  options.self_collision_box = Vec3(w, h, std::max(w, h));
  return options;
}

State make_state(const Model& model, const Options& options) {
  State state;
  const std::size_t n = model.vertex_count();
  state.position = model.initial_positions;
  state.previous_position = model.initial_positions;  // at rest
  state.force.assign(n, Vec3::Zero());
  if (!options.self_collision) return state;
  state.hash.keys.assign(n, 0);
  state.hash.order.assign(n, 0);
  state.hash.bucket_begin.assign(n, 0);
  state.hash.bucket_end.assign(n, 0);
  return state;
}

namespace {

const char* integrator_name(clothcmp::Integrator integrator) {
  switch (integrator) {
    case clothcmp::Integrator::verlet: return "verlet";
  }
  return "unknown";
}

class MyClothSolver final : public clothcmp::Solver {
 public:
  MyClothSolver(const Model& model, const Options& options)
      : model_(model), options_(options), state_(make_state(model, options)) {}

  std::string name() const override { return "mycloth"; }
  nlohmann::json settings() const override {
    return {{"integrator", integrator_name(options_.integrator)},
            {"dt", model_.dt},
            {"deformation_cap", options_.deformation_cap},
            {"deformation_cap_ratio", options_.deformation_cap_ratio},
            {"self_collision", options_.self_collision},
            {"damping_percent", model_.damping_percent}};
  }
  double dt() const override { return model_.dt; }
  void step() override { mycloth::step(model_, options_, state_); }
  double time() const override { return state_.time; }
  std::span<const Vec3> positions() const override { return state_.position; }
  void velocities(std::span<Vec3> out) const override {
    verlet_velocities(model_, state_, out);
  }
  const clothcmp::Failure& failure() const override { return state_.failure; }

 private:
  const Model& model_;
  Options options_;
  State state_;
};

}  // namespace

std::unique_ptr<clothcmp::Solver> make_solver(const Model& model, const Options& options) {
  return std::make_unique<MyClothSolver>(model, options);
}

}  // namespace mycloth
