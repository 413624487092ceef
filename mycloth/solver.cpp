// mycloth behind the common Solver interface, and its construction from a scene.
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/step_bound.h"
#include "core/text.h"
#include "mycloth/mycloth.h"

namespace mycloth {

Options options_from(const clothcmp::SceneDef& scene) {
  Options options;
  options.integrator = scene.mycloth.integrator;
  options.steps_per_frame = scene.steps_per_frame();
  options.dt = scene.step_dt();
  options.damping_model = scene.mycloth.damping_model;
  options.damping_percent = scene.cloth.damping;
  // The rate whose decay over the scene's step is CS184's factor: exp(-rate dt) = 1 - d/100.
  options.damping_rate = -std::log1p(-scene.cloth.damping / 100.0) / scene.step_dt();
  options.friction_model = scene.mycloth.friction_model;
  options.friction_reference_dt = scene.step_dt();
  options.contact_sdf_voxel = scene.bullet.sdf_voxel;
  options.contact_margin = scene.bullet.margin;
  options.deformation_cap = scene.mycloth.deformation_cap;
  options.deformation_cap_ratio = scene.mycloth.deformation_cap_ratio;
  options.self_collision = scene.mycloth.self_collision;
  const double w = 3.0 * scene.cloth.width / scene.cloth.num_width_points;
  const double h = 3.0 * scene.cloth.height / scene.cloth.num_height_points;
  options.self_collision_box = Vec3(w, h, std::max(w, h));
  return options;
}

bool step_consistent_plane_contact(const Options& options) {
  if (options.contact_rule == ContactRule::bullet_deformable) return true;
  return options.friction_model == StepLaw::per_second &&
         options.plane_contact == PlaneContact::resting;
}

namespace {

// The factor (1 - f) of CS184's contact rule at the run's step.
double contact_keep(const Options& options, double friction) {
  if (options.friction_model == StepLaw::per_step) return 1.0 - friction;
  if (friction >= 1.0) return 0.0;
  return std::pow(1.0 - friction, options.dt / options.friction_reference_dt);
}

}  // namespace

Setup make_setup(const Model& model, const Options& options) {
  Setup setup;
  setup.options = options;
  setup.dt = options.dt;
  setup.velocity_keep = options.damping_model == StepLaw::per_step
                            ? 1.0 - options.damping_percent / 100.0
                            : std::exp(-options.damping_rate * options.dt);
  for (const auto& sphere : model.spheres) {
    setup.sphere_keep.push_back(contact_keep(options, sphere.friction));
  }
  for (const auto& plane : model.planes) {
    setup.plane_keep.push_back(contact_keep(options, plane.friction));
  }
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
  if (options.integrator == Integrator::implicit_euler) {
    setup.implicit_euler = make_implicit_euler_setup(model, setup);
  }
  if (options.integrator == Integrator::xpbd) setup.xpbd = make_xpbd_setup(model, options);
  return setup;
}

State make_state(const Model& model, const Options& options) {
  State state;
  const std::size_t n = model.vertex_count();
  state.position = model.initial_positions;
  state.previous_position = model.initial_positions;  // at rest, or thrown:
  state.force.assign(n, Vec3::Zero());
  state.row_force.assign(model.nw, Vec3::Zero());
  // A model built by hand may leave initial_velocities empty: at rest.
  const bool thrown = model.initial_velocities.size() == n;
  if (has_velocity_state(options.integrator)) {
    state.velocity.assign(n, Vec3::Zero());
    if (thrown) state.velocity = model.initial_velocities;
    state.predicted_position = model.initial_positions;
  } else if (thrown) {
    // Verlet's velocity is (x - x_prev) / dt.
    for (std::size_t i = 0; i < n; ++i) {
      state.previous_position[i] -= model.initial_velocities[i] * options.dt;
    }
  }
  if (!options.self_collision) return state;
  state.hash.keys.assign(n, 0);
  state.hash.order.assign(n, 0);
  return state;
}

bool has_velocity_state(Integrator integrator) { return integrator != Integrator::verlet; }

namespace {

class MyClothSolver final : public clothcmp::Solver {
 public:
  MyClothSolver(const Model& model, const Options& options)
      : model_(model),
        setup_(make_setup(model, options)),
        state_(make_state(model, options)),
        warnings_(step_warnings(model, setup_)) {}

  std::string name() const override { return "mycloth"; }
  nlohmann::json settings() const override {
    const Options& o = setup_.options;
    nlohmann::json j = {
        {"integrator", clothcmp::integrator_name(o.integrator)},
        {"steps_per_frame", o.steps_per_frame},
        {"dt", o.dt},
        {"damping_model", clothcmp::step_law_name(o.damping_model)},
        {"friction_model", clothcmp::step_law_name(o.friction_model)},
        {"velocity_keep_per_step", setup_.velocity_keep},
        {"deformation_cap", o.deformation_cap},
        {"deformation_cap_ratio", o.deformation_cap_ratio},
        {"self_collision", o.self_collision},
        {"constraint_passes", o.constraint_passes},
        {"contact_rule",
         o.contact_rule == ContactRule::bullet_deformable ? "bullet_deformable" : "cs184"}};
    if (o.contact_rule == ContactRule::bullet_deformable) {
      j["contact_sdf_voxel"] = o.contact_sdf_voxel;
      j["contact_margin"] = o.contact_margin;
    } else {
      j["plane_contact"] = o.plane_contact == PlaneContact::resting ? "resting" : "crossing";
    }
    if (o.damping_model == StepLaw::per_step) {
      j["damping_percent"] = o.damping_percent;
    } else {
      j["damping_rate"] = o.damping_rate;
    }
    if (o.integrator == Integrator::implicit_euler) {
      j["newton_iterations"] = o.newton_iterations;
      j["contact_in_solve"] = o.contact_in_solve;
      j["newton_tolerance"] = o.newton_tolerance;
      j["linear_solver"] = o.linear_solver == LinearSolver::cholesky ? "cholesky" : "cg";
      j["cg_iterations"] = o.cg_iterations;
      j["cg_tolerance"] = o.cg_tolerance;
    }
    if (o.integrator == Integrator::xpbd) j["xpbd_iterations"] = o.xpbd_iterations;
    return j;
  }
  double dt() const override { return setup_.dt; }
  void step() override { mycloth::step(model_, setup_, state_); }
  double time() const override { return state_.time; }
  std::span<const Vec3> positions() const override { return state_.position; }
  void velocities(std::span<Vec3> out) const override { mycloth::velocities(setup_, state_, out); }
  const clothcmp::Failure& failure() const override { return state_.failure; }
  std::vector<std::string> warnings() const override { return warnings_; }
  nlohmann::json counters() const override {
    return {{"newton_iterations", state_.counters.newton_iterations},
            {"linear_iterations", state_.counters.linear_iterations},
            {"cap_corrections", state_.counters.cap_corrections},
            {"cap_steps", state_.counters.cap_steps},
            {"held_contacts", state_.counters.held_contacts}};
  }

 private:
  // Said once, at construction: the explicit integrators know the step their springs
  // allow (implicit_euler and xpbd have no such bound).
  static std::vector<std::string> step_warnings(const Model& model, const Setup& setup) {
    const Integrator integrator = setup.options.integrator;
    if (integrator != Integrator::verlet && integrator != Integrator::symplectic_euler) return {};
    const double bound = clothcmp::explicit_step_bound(model);
    if (!(setup.dt > bound)) return {};
    return {clothcmp::step_above_bound_warning(clothcmp::integrator_name(integrator), setup.dt,
                                               bound, "use a smaller step or implicit_euler")};
  }

  const Model& model_;
  Setup setup_;
  State state_;
  std::vector<std::string> warnings_;
};

}  // namespace

std::unique_ptr<clothcmp::Solver> make_solver(const Model& model, const Options& options) {
  return std::make_unique<MyClothSolver>(model, options);
}

}  // namespace mycloth
