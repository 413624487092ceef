#pragma once
// mycloth: our hand-written mass-spring cloth solver. Its `verlet` integrator
// reproduces CS184 ClothSim step for step (../shared/notes/cs184-clothsim.md):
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

// Run options taken from the scene's `mycloth` section (read-only during a run).
struct Options {
  clothcmp::Integrator integrator = clothcmp::Integrator::verlet;
  bool deformation_cap = true;
  double deformation_cap_ratio = 1.1;
  bool self_collision = true;
  Vec3 self_collision_box = Vec3::Ones();  // m, hash box size: 3 width/nw, 3 height/nh, max of both
};
Options options_from(const clothcmp::SceneDef& scene);

// The enabled springs of one kind and one grid direction: every grid point (x, y) with
// x in [x_begin, x_end) and y in [y_begin, nh) is tied to the point `offset` indices
// before it. Rows are contiguous in memory, so the force loop vectorises.
struct ForceBatch {
  int offset = 1;
  int x_begin = 0;
  int x_end = 0;
  int y_begin = 0;
  double stiffness = 0.0;            // N/m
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
  std::vector<std::size_t> first_spring;  // per vertex (and one past): its springs in Model::springs
};
CapLayout make_cap_layout(const Model& model, double max_ratio);

// Read-only data of a mycloth run, derived once from the Model and the options; any
// number of States can share it.
struct Setup {
  Options options;
  std::vector<ForceBatch> force_batches;  // enabled spring kinds only
  CapLayout cap;                          // when the deformation cap is on
};
Setup make_setup(const Model& model, const Options& options);

// Reusable buffers of the spatial hash; sized once, never reallocated in a step.
struct SpatialHashScratch {
  std::vector<std::uint64_t> keys;        // per vertex: packed integer box coordinates
  std::vector<std::int32_t> order;        // vertex indices sorted by (key, index)
  std::vector<std::int32_t> bucket_begin;  // per vertex: first slot of its box in `order`
  std::vector<std::int32_t> bucket_end;    // per vertex: one past the last slot
};

// The mutable state of one run. Arrays have one entry per vertex.
struct State {
  std::vector<Vec3> position;           // m
  std::vector<Vec3> previous_position;  // m, position one step ago (Verlet)
  std::vector<Vec3> force;              // N, scratch of the force stage
  std::vector<Vec3> row_force;          // N, scratch: one batch row's spring forces (nw)
  SpatialHashScratch hash;
  double time = 0.0;  // s
  std::int64_t step_count = 0;
  clothcmp::Failure failure;
};

// A state at rest in the model's initial positions; hash buffers only when used.
State make_state(const Model& model, const Options& options);

// Stages of one step, in order. Each reads the model and updates the state.
void accumulate_forces(const Model& model, const Setup& setup, State& state);  // forces.cpp
void integrate_verlet(const Model& model, State& state);                  // integrate.cpp
void self_collide(const Model& model, const Options& options, State& state);  // self_collision.cpp
void collide(const Model& model, State& state);                           // collide.cpp
void limit_deformation(const Model& model, const Setup& setup, State& state);  // constraints.cpp
bool check_finite(const Model& model, State& state);                      // check.cpp

// Elastic (spring) forces alone, added into `force`: minus the gradient of
// clothcmp::elastic_energy. Used by the force stage and by tests.
void add_spring_forces(const Model& model, std::span<const Vec3> position,
                       std::span<Vec3> force);

// CS184's deformation cap as a plain loop over every spring; the stage above gives the
// same result faster. Used by tests and as its definition.
void limit_deformation(const Model& model, double max_ratio, State& state);

// One full step of the chosen integrator (step.cpp).
void step(const Model& model, const Setup& setup, State& state);

// Velocity estimate of the Verlet state, (x - x_prev) / dt, in m/s.
void verlet_velocities(const Model& model, const State& state, std::span<Vec3> out);

std::unique_ptr<clothcmp::Solver> make_solver(const Model& model, const Options& options);

}  // namespace mycloth
