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

Setup make_setup(const Model& model, const Options& options) {
  Setup setup;
  setup.options = options;
  // CS184's six spring directions: (dx, dy) from a point back to its partner.
  struct Direction {
    clothcmp::SpringKind kind;
    int dx, dy;
  };
  constexpr Direction kDirections[] = {
      {clothcmp::SpringKind::structural, 1, 0}, {clothcmp::SpringKind::structural, 0, 1},
      {clothcmp::SpringKind::shearing, 1, 1},   {clothcmp::SpringKind::shearing, -1, 1},
      {clothcmp::SpringKind::bending, 2, 0},    {clothcmp::SpringKind::bending, 0, 2}};
  for (const Direction& direction : kDirections) {
    const int kind = static_cast<int>(direction.kind);
    if (!model.kind_enabled[kind]) continue;
    ForceBatch batch;
    batch.offset = direction.dy * model.nw + direction.dx;
    batch.x_begin = std::max(direction.dx, 0);
    batch.x_end = model.nw + std::min(direction.dx, 0);
    batch.y_begin = direction.dy;
    batch.stiffness = model.kind_stiffness[kind];
    if (batch.x_end <= batch.x_begin || batch.y_begin >= model.nh) continue;
    for (int y = batch.y_begin; y < model.nh; ++y) {
      for (int x = batch.x_begin; x < batch.x_end; ++x) {
        const int a = model.index(x, y);
        // Same expression as the Model's rest lengths, so the values are identical.
        batch.rest_length.push_back(
            (model.initial_positions[a] - model.initial_positions[a - batch.offset]).norm());
      }
    }
    setup.force_batches.push_back(std::move(batch));
  }
  if (options.deformation_cap) setup.cap = make_cap_layout(model, options.deformation_cap_ratio);
  return setup;
}

State make_state(const Model& model, const Options& options) {
  State state;
  const std::size_t n = model.vertex_count();
  state.position = model.initial_positions;
  state.previous_position = model.initial_positions;  // at rest
  state.force.assign(n, Vec3::Zero());
  state.row_force.assign(model.nw, Vec3::Zero());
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
      : model_(model), setup_(make_setup(model, options)), state_(make_state(model, options)) {}

  std::string name() const override { return "mycloth"; }
  nlohmann::json settings() const override {
    return {{"integrator", integrator_name(setup_.options.integrator)},
            {"dt", model_.dt},
            {"deformation_cap", setup_.options.deformation_cap},
            {"deformation_cap_ratio", setup_.options.deformation_cap_ratio},
            {"self_collision", setup_.options.self_collision},
            {"damping_percent", model_.damping_percent}};
  }
  double dt() const override { return model_.dt; }
  void step() override { mycloth::step(model_, setup_, state_); }
  double time() const override { return state_.time; }
  std::span<const Vec3> positions() const override { return state_.position; }
  void velocities(std::span<Vec3> out) const override {
    verlet_velocities(model_, state_, out);
  }
  const clothcmp::Failure& failure() const override { return state_.failure; }

 private:
  const Model& model_;
  Setup setup_;
  State state_;
};

}  // namespace

std::unique_ptr<clothcmp::Solver> make_solver(const Model& model, const Options& options) {
  return std::make_unique<MyClothSolver>(model, options);
}

}  // namespace mycloth
