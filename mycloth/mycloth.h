#pragma once
// mycloth: our hand-written mass-spring cloth solver. Its `verlet` integrator
// reproduces CS184 ClothSim step for step (docs/mycloth.md):
//   forces -> Verlet with percent damping -> self-collision -> colliders -> deformation cap.
// Each stage is a function f(const Model&, ..., State&) in its own file.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "core/solver.h"
#include "core/vec.h"

namespace mycloth {

using clothcmp::Model;
using clothcmp::Vec3;

using clothcmp::Integrator;
using clothcmp::StepLaw;

// How implicit_euler solves its linear systems.
enum class LinearSolver { conjugate_gradient, cholesky };

// How sphere and plane contacts are resolved. cs184: the seed write-up's projection to
// the surface (collide.cpp), every integrator. bullet_deformable: Bullet 3.24's deformable
// node contacts on velocities (collide_bullet.cpp), symplectic_euler only, for --matched.
enum class ContactRule { cs184, bullet_deformable };

// When the cs184 rule's plane acts on a point. crossing: CS184's, only when the point
// crossed it this step; the point ends kPlaneSurfaceOffset above, so one at rest is thrown
// up and hops, touching on a share of the steps that depends on the step. resting: also
// when the point is within that offset on the side it came from, so a point resting on
// the plane is in contact (friction, no throw) on every step, at any step size.
enum class PlaneContact { crossing, resting };

// CS184's SURFACE_OFFSET: a point that meets a plane ends this far on the side it came
// from (collide.cpp; implicit_euler's contacts end their step there too).
inline constexpr double kPlaneSurfaceOffset = 0.0001;  // m

// The options of one mycloth run (read-only during it). options_from() takes every default
// from the scene: its step, its damping and friction laws, its `mycloth` section.
struct Options {
  Integrator integrator = Integrator::verlet;
  int steps_per_frame = 30;  // the step is the frame interval / steps_per_frame
  double dt = 1.0 / 2700.0;  // s, derived: frame interval / steps_per_frame

  // Velocity damping. per_step: CS184's, the Verlet velocity term loses damping_percent
  // per cent at every step. per_second: velocity decays as exp(-damping_rate t), a linear
  // drag of rate damping_rate (1/s) whatever the step. options_from() sets
  // damping_rate = -ln(1 - damping/100) / dt_scene, so both laws agree at the scene's step.
  StepLaw damping_model = StepLaw::per_step;
  double damping_percent = 0.2;  // per cent per step
  double damping_rate = 0.0;     // 1/s

  // Contact friction. per_step: CS184's, x = x_prev + (1 - f)(target - x_prev) at every
  // step in contact. per_second: the same rule with (1 - f)^(dt / friction_reference_dt),
  // so the fraction of motion lost per second of contact does not depend on the step;
  // equal to per_step at the scene's step.
  StepLaw friction_model = StepLaw::per_step;
  double friction_reference_dt = 1.0 / 2700.0;  // s, the scene's step
  // With per_second friction, resting makes a plane's friction per second hold too: a
  // comparison's refined runs use it (compare/run/solvers.cpp, refined_spec).
  PlaneContact plane_contact = PlaneContact::crossing;

  // implicit_euler: Newton iterations on backward Euler (Baraff and Witkin 1998).
  int newton_iterations = 4;       // at most, per step
  double newton_tolerance = 1e-6;  // stop when |residual| <= tolerance * |m g dt| per vertex
  LinearSolver linear_solver = LinearSolver::conjugate_gradient;
  int cg_iterations = 200;  // at most, per linear solve
  // Relative residual of each linear solve. Loose by design: Newton iterates on, and at
  // 50x50, dt 1/90 the 1 s drape moves 21 mm from a converged solve at 0.1 against 19 mm
  // at 1e-6, while halving dt moves it 54 mm; 0.1 costs 1.45 ms a step, 1e-6 7.5 ms.
  double cg_tolerance = 0.1;
  // Sphere and plane contacts as constraints of the solve (Baraff and Witkin's filter,
  // section 5.3), not only the colliders after it: a stiff cloth at a large step is not
  // pushed out of the sphere against its own springs.
  bool contact_in_solve = false;

  ContactRule contact_rule = ContactRule::cs184;
  // bullet_deformable: distance and normal of a sphere as Bullet's sparse signed distance
  // field gives them (trilinear over a lattice of this spacing, m), 0 for the exact sphere;
  // and Bullet's margin, which the sphere shape is shrunk by (m, from the scene).
  double contact_sdf_voxel = 0.0;
  double contact_margin = 0.005;

  // xpbd: constraint passes per step (each step is one XPBD substep).
  int xpbd_iterations = 1;

  bool deformation_cap = true;
  double deformation_cap_ratio = 1.1;
  // Passes of the colliders and the cap per step, at most. CS184 makes one, and then the
  // cap may pull a point back inside a collider or leave a spring long. With more, the
  // passes go on until the cap finds every spring within its limit (the colliders' pass
  // before it then holds too), else a last collider pass ends the step: a large step
  // (implicit_euler at one per frame) keeps its contacts and its cap.
  int constraint_passes = 1;
  bool self_collision = true;
  Vec3 self_collision_box = Vec3::Ones();  // m, hash box size: 3 width/nw, 3 height/nh, max of both
};
Options options_from(const clothcmp::SceneDef& scene);

// Whether the plane contacts of a run with these options mean the same at every step, so
// that refining its step measures step error, not changed physics: the cs184 rule with
// per_second friction and resting plane contacts, or Bullet's rule (Coulomb friction on
// velocities, in contact on every step a point rests on the plane). False for CS184's
// own (per_step friction, crossing).
bool step_consistent_plane_contact(const Options& options);

// The enabled springs of one kind and one grid direction: every grid point (x, y) with
// x in [x_begin, x_end) and y in [y_begin, nh) is tied to the point `offset` indices
// before it. Rows are contiguous in memory, so the force loop vectorises.
struct ForceBatch {
  int offset = 1;
  int x_begin = 0;
  int x_end = 0;
  int y_begin = 0;
  double stiffness = 0.0;           // N/m
  std::vector<double> rest_length;  // m, row-major over the batch's points
};

// The deformation cap's view of the springs, for skipping blocks of vertices whose
// springs are all within their limits. CS184 gives every vertex up to six springs, one
// per direction, to the partner `offset[d]` indices before it.
struct CapLayout {
  static constexpr int kDirections = 6;
  static constexpr int kBlock = 16;  // vertices checked together
  std::array<int, kDirections> offset{};
  // Per direction and vertex: squared length a spring may safely have (m^2), +inf where
  // the vertex has no spring in that direction.
  std::array<std::vector<double>, kDirections> limit_squared;
  std::vector<std::size_t>
      first_spring;  // per vertex (and one past): its springs in Model::springs
};
CapLayout make_cap_layout(const Model& model, double max_ratio);

// Each integrator's own data, defined in its file: read-only parts in the Setup,
// buffers in the State (created by the integrator on its first step when absent).
struct ImplicitEulerSetup;      // implicit_euler.cpp
struct ImplicitEulerWorkspace;  // implicit_euler.cpp
struct XpbdSetup;               // xpbd.cpp
struct XpbdWorkspace;           // xpbd.cpp
struct StageScratch;            // stage_scratch.h: buffers of the force, cap and hash stages

// Read-only data of a mycloth run, derived once from the Model and the options; any
// number of States can share it.
struct Setup {
  Options options;
  double dt = 0.0;             // s, the step
  double velocity_keep = 1.0;  // velocity factor per step from the damping law
  // Per collider: the factor (1 - friction) of CS184's contact rule at this step.
  std::vector<double> sphere_keep;
  std::vector<double> plane_keep;
  std::vector<ForceBatch> force_batches;                     // enabled spring kinds only
  CapLayout cap;                                             // when the deformation cap is on
  std::shared_ptr<const ImplicitEulerSetup> implicit_euler;  // integrator implicit_euler
  std::shared_ptr<const XpbdSetup> xpbd;                     // integrator xpbd
};
Setup make_setup(const Model& model, const Options& options);
// From a Setup whose dt, velocity_keep and force_batches are already made.
std::shared_ptr<const ImplicitEulerSetup> make_implicit_euler_setup(const Model& model,
                                                                    const Setup& setup);
std::shared_ptr<const XpbdSetup> make_xpbd_setup(const Model& model, const Options& options);

// Work counters of a run, for summaries and benchmarks (cumulative over the run).
struct StepCounters {
  std::int64_t newton_iterations = 0;  // implicit_euler
  std::int64_t linear_iterations = 0;  // implicit_euler: CG iterations (cholesky: 1 per solve)
  std::int64_t cap_corrections = 0;    // springs the deformation cap shortened
  std::int64_t cap_steps = 0;          // steps in which it shortened at least one
  std::int64_t held_contacts = 0;      // implicit_euler, contact_in_solve: vertex-steps held
};

// Reusable buffers of the spatial hash; sized once, never reallocated in a step.
struct SpatialHashScratch {
  std::vector<std::uint64_t> keys;  // per vertex: packed integer box coordinates
  std::vector<std::int32_t> order;  // vertex indices by box, each box's in index order
};

// The mutable state of one run. Arrays have one entry per vertex.
struct State {
  std::vector<Vec3> position;           // m
  std::vector<Vec3> previous_position;  // m, position one step ago (every integrator)
  // m/s; empty for verlet (its velocity is (x - x_prev) / dt), else the integrator's own.
  std::vector<Vec3> velocity;
  // m, positions as the integrator left them, before collisions and the cap (velocity
  // integrators only): a vertex those stages moved gets v = (x - x_prev) / dt.
  std::vector<Vec3> predicted_position;
  std::vector<Vec3> force;      // N, scratch of the force stage
  std::vector<Vec3> row_force;  // N, scratch: one batch row's spring forces (nw)
  SpatialHashScratch hash;
  std::shared_ptr<ImplicitEulerWorkspace> implicit_euler;  // scratch; never shared by threads
  std::shared_ptr<XpbdWorkspace> xpbd;                     // scratch; never shared by threads
  std::shared_ptr<StageScratch> scratch;  // made on first use; never shared by threads
  StepCounters counters;
  double time = 0.0;  // s
  std::int64_t step_count = 0;
  clothcmp::Failure failure;
};

// A state at rest in the model's initial positions; hash buffers only when used.
State make_state(const Model& model, const Options& options);

// Stages of one step, in order. Each reads the model and updates the state.
void accumulate_forces(const Model& model, const Setup& setup, State& state);  // forces.cpp
// One integrator each: move every free vertex from x to its new position, x_prev = x.
void integrate_verlet(const Model& model, const Setup& setup, State& state);  // integrate.cpp
void integrate_symplectic_euler(const Model& model, const Setup& setup,
                                State& state);  // symplectic_euler.cpp
void integrate_implicit_euler(const Model& model, const Setup& setup,
                              State& state);                                // implicit_euler.cpp
void integrate_xpbd(const Model& model, const Setup& setup, State& state);  // xpbd.cpp
// Every integrator ends with this: each pinned vertex back at its initial position
// (current, previous and, with a velocity state, predicted), at rest (integrate.cpp).
void hold_pins(const Model& model, State& state);
void self_collide(const Model& model, const Options& options, State& state);  // self_collision.cpp
void collide(const Model& model, const Setup& setup, State& state);           // collide.cpp
// symplectic_euler with ContactRule::bullet_deformable, right after the integrator
// (collide_bullet.cpp): sets the velocities and positions of the vertices in contact.
void collide_bullet_deformable(const Model& model, const Setup& setup, State& state);
void limit_deformation(const Model& model, const Setup& setup, State& state);  // constraints.cpp
// Velocity integrators: velocities of the vertices that collisions or the cap moved
// (xpbd: of every vertex) from their positions, v = (x - x_prev) / dt (integrate.cpp).
void update_velocities(const Model& model, const Setup& setup, State& state);
bool check_finite(const Model& model, State& state);  // check.cpp

// Elastic (spring) forces alone, added into `force`: minus the gradient of
// clothcmp::elastic_energy. Used by the force stage and by tests.
void add_spring_forces(const Model& model, std::span<const Vec3> position, std::span<Vec3> force);

// CS184's deformation cap as a plain loop over every spring; the stage above gives the
// same result faster. Used by tests and as its definition.
void limit_deformation(const Model& model, double max_ratio, State& state);

// One full step of the chosen integrator (step.cpp).
void step(const Model& model, const Setup& setup, State& state);

// Velocities of the state in m/s: the integrator's own, or for verlet (x - x_prev) / dt.
void velocities(const Setup& setup, const State& state, std::span<Vec3> out);

// True for the integrators that carry velocities in the state.
bool has_velocity_state(Integrator integrator);

std::unique_ptr<clothcmp::Solver> make_solver(const Model& model, const Options& options);

}  // namespace mycloth
