#pragma once
// The oscillating cloth of the integrator tests (mycloth_verlet_test,
// mycloth_symplectic_euler_test, mycloth_implicit_euler_test, mycloth_xpbd_test), and
// their free-fall cloth: 8 x 8 points over 0.5 m, pinned at two corners and
// released flat at rest, with no collider, no self-collision, no deformation cap and no
// damping, so only the springs (CS184's ks 5000 N/m) and gravity act and the exact motion
// is smooth. It swings down like a hammock and keeps swinging, about 0.75 periods per
// second, its springs ringing. Gershgorin's explicit step bound is 5.2 ms, 14 times the
// scene's step of 1/2700 s, so every step used here is well inside it.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace oscillating_cloth {

using clothcmp::Vec3;

inline clothcmp::SceneDef scene() {
  clothcmp::SceneDef scene;
  scene.cloth.width = 0.5;
  scene.cloth.height = 0.5;
  scene.cloth.num_width_points = 8;
  scene.cloth.num_height_points = 8;
  scene.cloth.damping = 0.0;
  scene.cloth.pinned = {{0, 0}, {7, 0}};
  scene.mycloth.deformation_cap = false;
  scene.mycloth.self_collision = false;
  return scene;
}

// The scene's options with `integrator` at `steps_per_frame` steps per output frame.
inline mycloth::Options options(const clothcmp::SceneDef& scene, clothcmp::Integrator integrator,
                                int steps_per_frame) {
  mycloth::Options options = mycloth::options_from(scene);
  options.integrator = integrator;
  options.steps_per_frame = steps_per_frame;
  options.dt = scene.frame_interval() / steps_per_frame;
  return options;
}

// How a Verlet run starts from rest. cs184: x_prev = x0, what mycloth and CS184 do; that
// is a zero velocity half a step before t = 0, an O(dt) error in the initial velocity.
// taylor: x_prev = x0 + a(x0) dt^2 / 2, the Taylor start of a run at rest at t = 0.
// Velocity integrators start with v = 0 at t = 0 either way.
enum class Start { cs184, taylor };

// The free-fall cloth of the integrator tests: every spring kind disabled, no damping,
// colliders or self-collision, so every vertex falls on its own. The deformation cap runs
// (as in CS184) but never acts: every vertex falls alike, no spring changes length.
inline clothcmp::SceneDef free_fall_scene() {
  clothcmp::SceneDef scene;
  scene.cloth.num_width_points = 10;
  scene.cloth.num_height_points = 10;
  scene.cloth.enable_structural = false;
  scene.cloth.enable_shearing = false;
  scene.cloth.enable_bending = false;
  scene.cloth.damping = 0.0;
  scene.mycloth.self_collision = false;
  return scene;
}

// A run of the cloth: model, setup and state together.
struct Run {
  clothcmp::Model model;
  mycloth::Setup setup;
  mycloth::State state;

  Run(const clothcmp::SceneDef& scene, const mycloth::Options& options, Start start)
      : model(clothcmp::build_model(scene)),
        setup(mycloth::make_setup(model, options)),
        state(mycloth::make_state(model, options)) {
    if (start == Start::taylor && options.integrator == clothcmp::Integrator::verlet) {
      mycloth::State probe = state;
      mycloth::accumulate_forces(model, setup, probe);
      const double dt2 = setup.dt * setup.dt;
      for (int i = 0; i < model.vertex_count(); ++i) {
        if (model.pinned[i]) continue;
        state.previous_position[i] =
            model.initial_positions[i] + 0.5 * dt2 * probe.force[i] / model.mass[i];
      }
    }
  }

  void run_for(double seconds) {
    const long steps = std::lround(seconds / setup.dt);
    for (long s = 0; s < steps; ++s) mycloth::step(model, setup, state);
  }

  clothcmp::Energies energies() const {
    std::vector<Vec3> velocity(model.vertex_count());
    mycloth::velocities(setup, state, velocity);
    return clothcmp::energies(model, state.position, velocity);
  }
};

inline std::vector<Vec3> positions_after(clothcmp::Integrator integrator, int steps_per_frame,
                                         double seconds, Start start) {
  const clothcmp::SceneDef s = scene();
  Run run(s, options(s, integrator, steps_per_frame), start);
  run.run_for(seconds);
  return run.state.position;
}

inline double max_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, (a[i] - b[i]).norm());
  return largest;
}

// Errors at `seconds` of the runs at 30, 60 and 120 steps per frame against one at
// `reference_steps` steps per frame, and the observed orders log2(e_h / e_{h/2}).
struct Convergence {
  double error[3] = {0.0, 0.0, 0.0};  // m, max vertex distance; 30, 60, 120 steps per frame
  double order[2] = {0.0, 0.0};       // 30 -> 60, 60 -> 120
};

inline Convergence convergence(clothcmp::Integrator integrator, Start start, int reference_steps,
                               double seconds) {
  const std::vector<Vec3> reference = positions_after(integrator, reference_steps, seconds, start);
  Convergence c;
  const int steps[3] = {30, 60, 120};
  for (int k = 0; k < 3; ++k) {
    c.error[k] = max_distance(positions_after(integrator, steps[k], seconds, start), reference);
  }
  for (int k = 0; k < 2; ++k) c.order[k] = std::log2(c.error[k] / c.error[k + 1]);
  return c;
}

// The total energy's largest deviation from its initial value over a run at the scene's
// step, over the whole run and over its first and last thirds, with the kinetic energy's
// peak as the scale.
struct EnergyRecord {
  double peak_kinetic = 0.0;  // J
  double deviation = 0.0;     // J, max |E(t) - E(0)|
  double first_third = 0.0;   // J, the same over the first third of the run
  double last_third = 0.0;    // J, over the last third
  bool failed = false;
};

inline EnergyRecord energy_record(clothcmp::Integrator integrator, double seconds) {
  const clothcmp::SceneDef s = scene();
  Run run(s, options(s, integrator, s.steps_per_frame()), Start::cs184);
  const double initial = run.energies().total();
  const long steps = std::lround(seconds / run.setup.dt);
  EnergyRecord record;
  for (long n = 1; n <= steps; ++n) {
    mycloth::step(run.model, run.setup, run.state);
    const clothcmp::Energies e = run.energies();
    const double deviation = std::fabs(e.total() - initial);
    record.peak_kinetic = std::max(record.peak_kinetic, e.kinetic);
    record.deviation = std::max(record.deviation, deviation);
    if (3 * n <= steps) record.first_third = std::max(record.first_third, deviation);
    if (3 * n > 2 * steps) record.last_third = std::max(record.last_third, deviation);
  }
  record.failed = run.state.failure.failed;
  return record;
}

// The same energy deviation for forward (explicit) Euler, x += v dt, v += a(x) dt, on the
// same cloth and step: a non-symplectic integrator, to show the measure can tell.
inline double forward_euler_deviation(double seconds) {
  const clothcmp::SceneDef s = scene();
  const clothcmp::Model model = clothcmp::build_model(s);
  const double dt = s.step_dt();
  std::vector<Vec3> x = model.initial_positions;
  std::vector<Vec3> v(x.size(), Vec3::Zero());
  std::vector<Vec3> force(x.size());
  const double initial = clothcmp::energies(model, x, v).total();
  double largest = 0.0;
  const long steps = std::lround(seconds / dt);
  for (long n = 0; n < steps; ++n) {
    std::fill(force.begin(), force.end(), Vec3::Zero());
    mycloth::add_spring_forces(model, x, force);
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (model.pinned[i]) continue;
      x[i] += v[i] * dt;
      v[i] += (force[i] / model.mass[i] + model.gravity) * dt;
    }
    const double deviation = std::fabs(clothcmp::energies(model, x, v).total() - initial);
    if (!(deviation <= 1e300)) return INFINITY;
    largest = std::max(largest, deviation);
  }
  return largest;
}

// The sphere drape of the integrator tests: `scene` (one sphere) with `options` for
// `seconds`, the deepest vertex inside the sphere measured every `check_every` steps, and
// the state at the end. Stops at the first failure.
struct SphereDrape {
  Run run;
  double deepest = 0.0;  // m
  bool failed = false;
  std::string reason;
};
inline SphereDrape sphere_drape(const clothcmp::SceneDef& scene, const mycloth::Options& options,
                                double seconds, int check_every = 1) {
  SphereDrape drape{Run(scene, options, Start::cs184), 0.0, false, {}};
  const clothcmp::SphereDef& sphere = drape.run.model.spheres.at(0);
  const long steps = std::lround(seconds / drape.run.setup.dt);
  for (long s = 1; s <= steps; ++s) {
    mycloth::step(drape.run.model, drape.run.setup, drape.run.state);
    if (drape.run.state.failure.failed) {
      drape.failed = true;
      drape.reason = drape.run.state.failure.reason;
      break;
    }
    if (s % check_every != 0) continue;
    for (const Vec3& x : drape.run.state.position) {
      drape.deepest = std::max(drape.deepest, clothcmp::sphere_penetration(sphere, x));
    }
  }
  return drape;
}

}  // namespace oscillating_cloth
