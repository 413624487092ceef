// The implicit_euler integrator (backward Euler, Baraff and Witkin 1998): on an
// oscillating cloth it converges at first order and loses energy without ever gaining
// any; free fall follows backward Euler's closed form to rounding; it drapes the sphere
// without sinking into it, stays stable at ks 500 000 with one step per frame, never moves
// a pin, repeats itself bit for bit, and reports numeric trouble instead of crashing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "core/stability.h"
#include "core/step_bound.h"
#include "mycloth/mycloth.h"
#include "oscillating_cloth.h"
#include "tests/oscillating_cloth.h"

namespace {

using clothcmp::Integrator;
using clothcmp::StepLaw;
using clothcmp::Vec3;

clothcmp::SceneDef scene_file(const std::string& name) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + name);
}

// The scene's options with implicit_euler at `steps_per_frame` steps per output frame.
mycloth::Options implicit_options(const clothcmp::SceneDef& scene, int steps_per_frame) {
  mycloth::Options options = mycloth::options_from(scene);
  options.integrator = Integrator::implicit_euler;
  options.steps_per_frame = steps_per_frame;
  options.dt = scene.frame_interval() / steps_per_frame;
  return options;
}

// A run: model, setup and state together.
struct Simulation {
  clothcmp::Model model;
  mycloth::Setup setup;
  mycloth::State state;

  Simulation(const clothcmp::SceneDef& scene, const mycloth::Options& options)
      : model(clothcmp::build_model(scene)),
        setup(mycloth::make_setup(model, options)),
        state(mycloth::make_state(model, options)) {}

  long steps_in(double seconds) const { return std::lround(seconds / setup.dt); }
  void run_for(double seconds) {
    for (long s = steps_in(seconds); s > 0; --s) mycloth::step(model, setup, state);
  }
  clothcmp::Energies energies() const {
    std::vector<Vec3> velocity(model.vertex_count());
    mycloth::velocities(setup, state, velocity);
    return clothcmp::energies(model, state.position, velocity);
  }
};

double max_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, (a[i] - b[i]).norm());
  return largest;
}

// The oscillating cloth of tests/oscillating_cloth.h (its springs ring at
// sqrt(k / m) = 92 rad/s, 15 Hz).
using oscillating_cloth::free_fall_scene;
clothcmp::SceneDef oscillating_scene() { return oscillating_cloth::scene(); }

// Newton solved to convergence: the error is then backward Euler's own, not the solver's.
mycloth::Options converged(mycloth::Options options) {
  options.newton_iterations = 50;
  options.newton_tolerance = 1e-10;
  options.cg_tolerance = 1e-10;
  options.cg_iterations = 1000;
  return options;
}

std::vector<Vec3> oscillating_positions(int steps_per_frame, double seconds) {
  const clothcmp::SceneDef scene = oscillating_scene();
  Simulation run(scene, converged(implicit_options(scene, steps_per_frame)));
  run.run_for(seconds);
  EXPECT_FALSE(run.state.failure.failed) << run.state.failure.reason;
  return run.state.position;
}

// Errors after 0.5 s (the cloth mid-swing) at 8, 16 and 32 steps per frame (dt = 1/720,
// 1/1440, 1/2880 s) against 512 steps per frame. Measured: 15.8, 8.50 and 4.59 mm, orders
// 0.90 and 0.89: first order, the ratios a little under 2 from the h^2 term (omega dt =
// 0.13 to 0.03 for omega = sqrt(k / m) = 92 rad/s).
TEST(ImplicitEulerConvergence, FirstOrderOnTheOscillatingCloth) {
  const double seconds = 0.5;
  const std::vector<Vec3> reference = oscillating_positions(512, seconds);
  const int steps[3] = {8, 16, 32};
  double error[3];
  for (int k = 0; k < 3; ++k) {
    error[k] = max_distance(oscillating_positions(steps[k], seconds), reference);
  }
  const double order[2] = {std::log2(error[0] / error[1]), std::log2(error[1] / error[2])};
  for (int k = 0; k < 3; ++k) {
    RecordProperty("error_" + std::to_string(steps[k]), clothcmp::format_double(error[k]));
  }
  RecordProperty("order_8_16", clothcmp::format_double(order[0]));
  RecordProperty("order_16_32", clothcmp::format_double(order[1]));
  EXPECT_NEAR(order[0], 1.0, 0.3);
  EXPECT_NEAR(order[1], 1.0, 0.3);
  // The method's error, not rounding's nor a broken run's (measured 15.8 mm).
  EXPECT_GT(error[0], 5e-3);
  EXPECT_LT(error[0], 5e-2);
}

// Backward Euler with constant acceleration g: v_n = v_{n-1} + g dt = n g dt and
// x_n = x_{n-1} + v_n dt = x0 + g dt^2 n(n+1)/2, the same positions as symplectic Euler.
// With no spring J = M, so Newton's first step is exact and the second check stops.
TEST(ImplicitEulerFreeFall, MatchesItsClosedForm) {
  const clothcmp::SceneDef scene = free_fall_scene();
  const mycloth::Options options = implicit_options(scene, 1);  // dt = 1/90 s
  Simulation run(scene, options);
  ASSERT_EQ(run.setup.velocity_keep, 1.0);
  const double dt = run.setup.dt;
  const double g = run.model.gravity.y();
  const double eps = std::numeric_limits<double>::epsilon();
  const int steps = 90;  // 1 s: the cloth falls 4.95 m
  for (int n = 1; n <= steps; ++n) {
    mycloth::step(run.model, run.setup, run.state);
    ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
    const double velocity = n * g * dt;
    const double fallen = 0.5 * g * dt * dt * n * (n + 1.0);
    // Rounding: each step rounds v (|v| <= |velocity|) and x (|x| <= 1 + |fallen|) to a
    // few eps; a velocity error made at step k carries on into x for the n - k steps
    // left: at most n eps |velocity| for v and n^2 eps (1 + |fallen|) for x.
    const double v_rounding = 4.0 * n * eps * std::fabs(velocity);
    const double x_rounding = 4.0 * n * n * eps * (1.0 + std::fabs(fallen));
    for (int i = 0; i < run.model.vertex_count(); ++i) {
      const Vec3& x0 = run.model.initial_positions[i];
      const Vec3& x = run.state.position[i];
      const Vec3& v = run.state.velocity[i];
      // Gravity is along y only: x and z are untouched, bit for bit.
      ASSERT_EQ(x.x(), x0.x()) << "vertex " << i << " step " << n;
      ASSERT_EQ(x.z(), x0.z()) << "vertex " << i << " step " << n;
      ASSERT_EQ(v.x(), 0.0);
      ASSERT_EQ(v.z(), 0.0);
      ASSERT_NEAR(v.y(), velocity, v_rounding) << "vertex " << i << " step " << n;
      ASSERT_NEAR(x.y() - x0.y(), fallen, x_rounding) << "vertex " << i << " step " << n;
    }
  }
  // After 1 s, relative to the distance fallen. Measured: 1.8e-16, about one eps; the
  // bound above allows 4 n^2 eps (1 + |fallen|) / |fallen| ~ 9e-12.
  const double fallen = 0.5 * g * dt * dt * steps * (steps + 1.0);
  const double error = std::fabs(run.state.position[0].y() - 1.0 - fallen) / std::fabs(fallen);
  RecordProperty("relative_error", clothcmp::format_double(error));
  EXPECT_LT(error, 1e-14);
  // One Newton iteration per step, one conjugate gradient iteration each.
  EXPECT_EQ(run.state.counters.newton_iterations, steps);
  EXPECT_EQ(run.state.counters.linear_iterations, steps);
}

// The damping law's drag is implicit: with c dt = -ln(keep), v_n = (v_{n-1} + g dt) /
// (1 + c dt). CS184's 20 % per step (keep 0.8) for 10 steps, against that recurrence.
TEST(ImplicitEulerFreeFall, DragIsImplicit) {
  clothcmp::SceneDef scene = free_fall_scene();
  scene.cloth.damping = 20.0;
  Simulation run(scene, implicit_options(scene, 1));
  ASSERT_EQ(run.setup.velocity_keep, 0.8);
  const double dt = run.setup.dt;
  const double g = run.model.gravity.y();
  const double drag_dt = -std::log(0.8);
  double velocity = 0.0, height = 1.0;
  for (int n = 1; n <= 10; ++n) {
    mycloth::step(run.model, run.setup, run.state);
    ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
    velocity = (velocity + g * dt) / (1.0 + drag_dt);
    height += velocity * dt;
    // Rounding only (measured: 1.4e-16 relative in v, 0 in x; bounds 1e-14).
    EXPECT_NEAR(run.state.velocity[0].y(), velocity, 1e-14 * std::fabs(velocity)) << n;
    EXPECT_NEAR(run.state.position[0].y(), height, 1e-14) << n;
  }
  // Not the keep factor applied after an undamped step, (v + g dt) keep.
  EXPECT_GT(std::fabs(run.state.velocity[0].y() - g * dt * 0.8 * (1 - std::pow(0.8, 10)) / 0.2),
            1e-3);
}

// Implicit Euler is dissipative: at zero damping the total energy never rises above its
// initial value and decays. One step per frame (dt = 1/90 s) for 3 s, the default solver
// options (at most 4 Newton iterations). Measured: initial total 367.5 J, peak kinetic
// energy 71 J, 81 J gone at 3 s, and the energy falls at every step (largest rise 0).
TEST(ImplicitEulerEnergy, DecaysAtZeroDampingAndNeverGrows) {
  const clothcmp::SceneDef scene = oscillating_scene();
  Simulation run(scene, implicit_options(scene, 1));
  ASSERT_EQ(run.setup.velocity_keep, 1.0);
  const double initial = run.energies().total();
  RecordProperty("initial_J", clothcmp::format_double(initial));
  double previous = initial, highest = initial, largest_rise = 0.0, peak_kinetic = 0.0;
  for (long s = run.steps_in(3.0); s > 0; --s) {
    mycloth::step(run.model, run.setup, run.state);
    ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
    const clothcmp::Energies e = run.energies();
    highest = std::max(highest, e.total());
    largest_rise = std::max(largest_rise, e.total() - previous);
    peak_kinetic = std::max(peak_kinetic, e.kinetic);
    previous = e.total();
  }
  const double lost = initial - previous;
  RecordProperty("peak_kinetic_J", clothcmp::format_double(peak_kinetic));
  RecordProperty("lost_J", clothcmp::format_double(lost));
  RecordProperty("largest_rise_J", clothcmp::format_double(largest_rise));
  // Never above the start, beyond the rounding of a total of 370 J summed over 64
  // vertices and 300 springs (~1e-13 J): 1e-10 J.
  EXPECT_LE(highest, initial + 1e-10);
  // Step to step it only falls, to the same rounding.
  EXPECT_LE(largest_rise, 1e-10);
  // It did move (kinetic energy well above rounding), and lost a good part of it.
  EXPECT_GT(peak_kinetic, 1.0);
  EXPECT_GT(lost, 0.5 * peak_kinetic);
}

// The sphere drape with the scene's own options (deformation cap on, self-collision off)
// and the per-second damping law, at 10 steps per frame (dt = 1/900 s) for 1.5 s: the
// cloth falls onto the sphere at about 0.35 s and settles. Checked at every frame: no
// vertex more than 1 mm inside the sphere. Measured: 0.47 mm at most (the deformation
// cap, which runs after the collision, pulls some vertices back in; at 1 step per frame
// it pulls them 4.9 mm in).
TEST(ImplicitEulerDrape, NoVertexMoreThanAMillimetreInsideTheSphere) {
  const clothcmp::SceneDef scene = scene_file("drape_sphere.json");
  mycloth::Options options = implicit_options(scene, 10);
  options.damping_model = StepLaw::per_second;
  ASSERT_EQ(scene.spheres.size(), 1u);
  const oscillating_cloth::SphereDrape drape =
      oscillating_cloth::sphere_drape(scene, options, 1.5, options.steps_per_frame);
  ASSERT_FALSE(drape.failed) << drape.reason;
  const oscillating_cloth::Run& run = drape.run;
  const clothcmp::SphereDef& sphere = run.model.spheres[0];
  RecordProperty("deepest_mm", clothcmp::format_double(1e3 * drape.deepest));
  EXPECT_GT(drape.deepest, 0.0);  // the cloth did reach the sphere
  EXPECT_LT(drape.deepest, 1e-3);
  // The vertex nearest the cloth's centre rests on the sphere's top, within 1 cm.
  int centre = 0;
  const auto centre_distance = [&](int i) {
    const Vec3& x = run.model.initial_positions[i];
    return std::hypot(x.x() - 0.5 * scene.cloth.width, x.z() - 0.5 * scene.cloth.height);
  };
  for (int i = 1; i < run.model.vertex_count(); ++i) {
    if (centre_distance(i) < centre_distance(centre)) centre = i;
  }
  EXPECT_NEAR(run.state.position[centre].y(), sphere.origin.y() + sphere.radius, 0.01);
}

// The stability case: ks 500 000 N/m, one step per frame (dt = 1/90 s, 67 times
// Gershgorin's explicit bound of 165 us), the sphere drape for 1 s with the scene's
// options and the per-second damping law. Nothing fails, everything stays finite, and the
// largest spring strain over every frame stays below 0.5. Measured: 0.20 (0.31 with the
// conjugate gradient stopped at a relative 0.1), at the edge of the contact: the cloth
// hits at 3.4 m/s, 3.8 cm a step against a 2 cm grid, and the collision stage pushes the
// vertices that went inside back out; at 10 steps per frame it is 0.04.
TEST(ImplicitEulerStability, StiffSpringsAtOneStepPerFrame) {
  clothcmp::SceneDef scene = scene_file("drape_sphere.json");
  scene.cloth.ks = 500000.0;
  mycloth::Options options = implicit_options(scene, 1);
  options.damping_model = StepLaw::per_second;
  Simulation run(scene, options);
  EXPECT_GT(run.setup.dt, 50.0 * clothcmp::explicit_step_bound(run.model));
  double largest_strain = 0.0, lowest = 1.0;
  for (long s = run.steps_in(1.0); s > 0; --s) {
    mycloth::step(run.model, run.setup, run.state);
    ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
    for (int i = 0; i < run.model.vertex_count(); ++i) {
      ASSERT_TRUE(run.state.position[i].allFinite()) << "vertex " << i;
      ASSERT_TRUE(run.state.velocity[i].allFinite()) << "vertex " << i;
    }
    const clothcmp::StateFigures figures = clothcmp::state_figures(run.model, run.state.position);
    largest_strain = std::max(largest_strain, figures.max_strain);
    lowest = std::min(lowest, figures.min_height);
  }
  RecordProperty("max_strain", clothcmp::format_double(largest_strain));
  EXPECT_LT(largest_strain, 0.5);
  EXPECT_LT(lowest, 0.3);  // it did fall past the sphere's top (0.4 m) and drape
}

// At one step per frame CS184's single pass of colliders and cap per step is what fails
// on the hard cases, not the integrator: the cap pulls a point back inside the sphere, or
// a fast impact leaves springs past twice their length (the stability rules' bounds).
// constraint_passes repeats the pass until the cap settles, ending on the colliders.
TEST(ImplicitEulerStability, ConstraintPassesKeepContactAndCapAtOneStepPerFrame) {
  struct Case {
    const char* file;
    double seconds;
  };
  for (const Case c :
       {Case{"hard/cs184_step_1_90.json", 0.5}, Case{"hard/thrown_20ms.json", 0.1}}) {
    const clothcmp::SceneDef scene = scene_file(c.file);
    const double spacing = scene.cloth.width / (scene.cloth.num_width_points - 1);
    // Per setting, over the run: the largest strain and the deepest point.
    double strain[2] = {}, depth[2] = {};
    for (const int passes : {1, 100}) {
      mycloth::Options options = implicit_options(scene, 1);
      options.damping_model = StepLaw::per_second;
      options.constraint_passes = passes;
      Simulation run(scene, options);
      const int k = passes == 1 ? 0 : 1;
      for (long s = run.steps_in(c.seconds); s > 0; --s) {
        mycloth::step(run.model, run.setup, run.state);
        ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
        const clothcmp::StateFigures f = clothcmp::state_figures(run.model, run.state.position);
        strain[k] = std::max(strain[k], f.max_strain);
        depth[k] = std::max(depth[k], f.max_penetration);
      }
    }
    RecordProperty(std::string(c.file) + " one pass",
                   clothcmp::format_double(strain[0]) + " " + clothcmp::format_double(depth[0]));
    RecordProperty(std::string(c.file) + " 100 passes",
                   clothcmp::format_double(strain[1]) + " " + clothcmp::format_double(depth[1]));
    // One pass breaks a rule: a spring past twice its length or a point a grid spacing deep.
    EXPECT_TRUE(strain[0] > 1.0 || depth[0] > spacing) << c.file;
    // Passes: within both (measured 0.65 strain at the throw's impact, where the cap
    // has not settled after 100 passes).
    EXPECT_LT(strain[1], 0.8) << c.file;
    EXPECT_LT(depth[1], 0.1 * spacing) << c.file;
  }
}

// ks 500 000 at one step per frame. With the contacts left to the colliders after the
// solve, they push the stiff cloth out of the sphere against its own springs at every
// step and the cap holds those springs 10 % long, until the energy rule stops the run
// (0.878 s in the stability suite). Held inside the solve (contact_in_solve), the contacts
// are part of what the springs balance and every rule holds.
TEST(ImplicitEulerStability, ContactsInsideTheSolveKeepTheStiffClothWithinTheRules) {
  const clothcmp::SceneDef scene = scene_file("hard/ks_500000.json");
  for (const bool in_solve : {false, true}) {
    mycloth::Options options = implicit_options(scene, 1);
    options.damping_model = StepLaw::per_second;
    options.constraint_passes = 100;
    options.contact_in_solve = in_solve;
    Simulation run(scene, options);
    clothcmp::StabilityMonitor monitor(run.model, scene.stability);
    std::vector<Vec3> velocity(run.model.vertex_count());
    mycloth::velocities(run.setup, run.state, velocity);
    monitor.start(run.state.position, velocity);
    clothcmp::Failure failure;
    for (long s = run.steps_in(1.2); s > 0 && !failure.failed; --s) {
      mycloth::step(run.model, run.setup, run.state);
      ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
      mycloth::velocities(run.setup, run.state, velocity);
      failure = monitor.check(run.state.time, run.state.step_count, run.state.position, velocity);
    }
    if (in_solve) {
      EXPECT_FALSE(failure.failed) << failure.reason;
      EXPECT_GT(run.state.counters.held_contacts, 0);
    } else {
      EXPECT_TRUE(failure.failed);
      EXPECT_EQ(failure.rule, "energy") << failure.reason;
      EXPECT_EQ(run.state.counters.held_contacts, 0);
    }
  }
}

// Pinned vertices never move, bit for bit, and have zero velocity: CS184's pinned4 scene
// as it loads (self-collision on), at 1 and 3 steps per frame for 0.5 s.
TEST(ImplicitEulerPins, PinnedVerticesNeverMove) {
  const clothcmp::SceneDef scene = scene_file("cs184/pinned4.json");
  for (const int steps_per_frame : {1, 3}) {
    Simulation run(scene, implicit_options(scene, steps_per_frame));
    ASSERT_EQ(run.model.pinned_indices.size(), 4u);
    ASSERT_TRUE(run.setup.options.self_collision);
    for (long s = run.steps_in(0.5); s > 0; --s) {
      mycloth::step(run.model, run.setup, run.state);
      ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
      for (const int i : run.model.pinned_indices) {
        const Vec3& x0 = run.model.initial_positions[i];
        ASSERT_EQ(run.state.position[i], x0) << "pin " << i << " step " << s;
        ASSERT_EQ(run.state.previous_position[i], x0) << "pin " << i << " step " << s;
        ASSERT_EQ(run.state.velocity[i], Vec3::Zero()) << "pin " << i << " step " << s;
      }
    }
    // The rest of the cloth did move: it sags tens of centimetres.
    EXPECT_GT(max_distance(run.state.position, run.model.initial_positions), 0.1);
  }
}

// The same run twice gives bit-identical states, and a copy of a state carried on (it
// shares the first's scratch workspace) gives the same steps as the original: a step
// depends only on the positions and velocities.
TEST(ImplicitEulerDeterminism, BitIdenticalRuns) {
  const clothcmp::SceneDef scene = scene_file("drape_sphere.json");
  const mycloth::Options options = implicit_options(scene, 1);
  Simulation a(scene, options), b(scene, options);
  a.run_for(0.5);  // onto the sphere
  b.run_for(0.5);
  EXPECT_EQ(a.state.position, b.state.position);
  EXPECT_EQ(a.state.velocity, b.state.velocity);
  mycloth::State copy = a.state;
  for (int s = 0; s < 5; ++s) {
    mycloth::step(a.model, a.setup, a.state);
    mycloth::step(a.model, a.setup, copy);
  }
  EXPECT_EQ(a.state.position, copy.position);
  EXPECT_EQ(a.state.velocity, copy.velocity);
  EXPECT_EQ(a.state.counters.newton_iterations, copy.counters.newton_iterations);
  EXPECT_GT(a.state.counters.linear_iterations, a.state.counters.newton_iterations);
}

// The sparse Cholesky solver gives the same steps as the conjugate gradient, both solved
// tightly. Measured after 1 s on the oscillating cloth: 9.3e-12 m apart.
TEST(ImplicitEulerLinearSolvers, CholeskyAgreesWithConjugateGradient) {
  const clothcmp::SceneDef scene = oscillating_scene();
  mycloth::Options cg = converged(implicit_options(scene, 1));
  mycloth::Options cholesky = cg;
  cholesky.linear_solver = mycloth::LinearSolver::cholesky;
  Simulation a(scene, cg), b(scene, cholesky);
  a.run_for(1.0);
  b.run_for(1.0);
  ASSERT_FALSE(a.state.failure.failed) << a.state.failure.reason;
  ASSERT_FALSE(b.state.failure.failed) << b.state.failure.reason;
  const double distance = max_distance(a.state.position, b.state.position);
  RecordProperty("distance_m", clothcmp::format_double(distance));
  EXPECT_LT(distance, 1e-9);
  EXPECT_GT(max_distance(a.state.position, a.model.initial_positions), 0.1);
}

// A non-finite velocity is numeric trouble: the step records when, where and why, and
// leaves the state as it was, without throwing.
TEST(ImplicitEulerFailure, NonFiniteInputIsReportedNotThrown) {
  const clothcmp::SceneDef scene = oscillating_scene();
  Simulation run(scene, implicit_options(scene, 1));
  run.run_for(0.1);
  const std::vector<Vec3> before = run.state.position;
  run.state.velocity[20].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NO_THROW(mycloth::step(run.model, run.setup, run.state));
  ASSERT_TRUE(run.state.failure.failed);
  EXPECT_EQ(run.state.failure.vertex, 20);
  EXPECT_NE(run.state.failure.reason.find("non-finite"), std::string::npos);
  EXPECT_EQ(run.state.position, before);
}

}  // namespace
