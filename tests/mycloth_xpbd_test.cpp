// Integrator xpbd (mycloth/xpbd.cpp): one step is one XPBD substep with compliance 1/k.
// It converges at first order to the fine-step solution, falls freely as its recurrence
// says, does not gain energy, balances gravity with the springs' force (exactly for one
// spring, to O(dt^2) for a cloth), keeps the drape outside the sphere, never moves a
// pin, repeats itself bit for bit, and stops cleanly on a degenerate spring.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"
#include "oscillating_cloth.h"
#include "tests/oscillating_cloth.h"

namespace {

using clothcmp::Integrator;
using clothcmp::Vec3;

// A simulation: a model, its xpbd setup and a state, stepped together.
struct Sim {
  clothcmp::Model model;
  mycloth::Setup setup;
  mycloth::State state;

  Sim(clothcmp::Model m, const mycloth::Options& options)
      : model(std::move(m)),
        setup(mycloth::make_setup(model, options)),
        state(mycloth::make_state(model, options)) {}

  // Steps n times; false (with the reason recorded) if the run failed.
  bool steps(long n) {
    for (long s = 0; s < n; ++s) {
      mycloth::step(model, setup, state);
      if (state.failure.failed) {
        ADD_FAILURE() << "failed at " << state.failure.time << " s, vertex " << state.failure.vertex
                      << ": " << state.failure.reason;
        return false;
      }
    }
    return true;
  }
};

// The scene's options with xpbd at `steps_per_frame` steps per frame.
mycloth::Options xpbd_options(const clothcmp::SceneDef& scene, int steps_per_frame,
                              int iterations = 1) {
  mycloth::Options options = mycloth::options_from(scene);
  options.integrator = Integrator::xpbd;
  options.steps_per_frame = steps_per_frame;
  options.dt = scene.frame_interval() / steps_per_frame;
  options.xpbd_iterations = iterations;
  return options;
}

// Steps of `options` in `seconds` (a whole number of them in every use here).
long step_count(const mycloth::Options& options, double seconds) {
  return std::lround(seconds / options.dt);
}

// A vertical cloth hanging from its pinned top row, damped by a drag of 27 1/s (1 % per
// scene step) so it settles. The z jitter is removed (rest lengths follow), so the cloth
// and gravity lie in one plane and no slow out-of-plane mode is left creeping.
clothcmp::Model hanging_model(clothcmp::SceneDef& scene) {
  scene.cloth.orientation = clothcmp::Orientation::vertical;
  scene.cloth.pinned.clear();
  for (int x = 0; x < scene.cloth.num_width_points; ++x) {
    scene.cloth.pinned.push_back({x, scene.cloth.num_height_points - 1});
  }
  scene.cloth.damping = 1.0;
  scene.mycloth.damping_model = clothcmp::StepLaw::per_second;
  scene.mycloth.self_collision = false;
  scene.mycloth.deformation_cap = false;
  clothcmp::Model model = clothcmp::build_model(scene);
  for (Vec3& x : model.initial_positions) x.z() = 0.0;
  for (clothcmp::Spring& s : model.springs) {
    s.rest_length = (model.initial_positions[s.a] - model.initial_positions[s.b]).norm();
  }
  return model;
}

double max_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

// 1. Convergence on the oscillating cloth (tests/oscillating_cloth.h) at 0.2 s, against
// a run at 1920 steps per frame (16 times the finest here; its own error, 1/16 of the
// finest run's, raises the observed orders by about 0.03). Each substep corrects by the
// springs at the predicted positions x* = x + dt v + dt^2 g, the spring force of a time
// dt later than Verlet's: an O(dt^3) change per step, an O(dt) change of acceleration,
// so positions converge at first order in dt (Verlet's force at x would give 2).
// Measured: errors 4.98e-4, 2.56e-4, 1.27e-4 m at 30, 60, 120 steps per frame; orders
// 0.960 and 1.016. Bounds: each order within 0.3 of 1; the error at the scene's step
// under 1 mm.
TEST(XpbdConvergence, FirstOrderOnTheOscillatingCloth) {
  const oscillating_cloth::Convergence c =
      oscillating_cloth::convergence(Integrator::xpbd, oscillating_cloth::Start::cs184, 1920, 0.2);
  for (int k = 0; k < 3; ++k) {
    RecordProperty("error_" + std::to_string(30 << k), clothcmp::format_double(c.error[k]));
  }
  RecordProperty("order_30_60", clothcmp::format_double(c.order[0]));
  RecordProperty("order_60_120", clothcmp::format_double(c.order[1]));
  EXPECT_NEAR(c.order[0], 1.0, 0.3);
  EXPECT_NEAR(c.order[1], 1.0, 0.3);
  EXPECT_LT(c.error[0], 1e-3);
}

using oscillating_cloth::free_fall_scene;

// 2. Free fall: with no constraint the recurrence is v_n = v_{n-1} + g dt,
// x_n = x_{n-1} + v_n dt, whose closed form is v_n = n g dt, x_n = x0 + g dt^2 n(n+1)/2.
TEST(XpbdFreeFall, MatchesClosedFormOfItsRecurrence) {
  const clothcmp::SceneDef scene = free_fall_scene();
  Sim run(clothcmp::build_model(scene), xpbd_options(scene, scene.steps_per_frame()));
  ASSERT_TRUE(run.setup.options.deformation_cap);  // runs, but all points fall alike
  const double dt = run.setup.dt;
  const double g = run.model.gravity.y();
  const double eps = std::numeric_limits<double>::epsilon();
  double position_ratio = 0.0, velocity_ratio = 0.0;  // worst error / its bound
  const int steps = 2700;                             // 1 s: the cloth falls 4.9 m
  for (int n = 1; n <= steps; ++n) {
    ASSERT_TRUE(run.steps(1));
    const double closed_x = 0.5 * g * dt * dt * n * (n + 1.0);
    const double closed_v = n * g * dt;
    // Rounding, as in the Verlet test: each step rounds x (|x| <= 1 + |closed_x|) to
    // ~eps; that error carries on in the velocity (x - x_prev) / dt, so positions drift
    // by up to n^2 eps |x| and velocities by up to n eps |x| / dt, with a factor 2 for
    // the two roundings per step. Measured: 0.103 of each bound at worst.
    const double x_bound = n * (n + 1.0) * eps * (1.0 + std::fabs(closed_x));
    const double v_bound = 2.0 * n * eps * (1.0 + std::fabs(closed_x)) / dt;
    for (int i = 0; i < run.model.vertex_count(); ++i) {
      const Vec3& x0 = run.model.initial_positions[i];
      const Vec3& x = run.state.position[i];
      const Vec3& v = run.state.velocity[i];
      // Gravity is along y only: x and z are untouched, bit for bit.
      ASSERT_EQ(x.x(), x0.x()) << "vertex " << i << " step " << n;
      ASSERT_EQ(x.z(), x0.z()) << "vertex " << i << " step " << n;
      ASSERT_EQ(v.x(), 0.0) << "vertex " << i << " step " << n;
      ASSERT_EQ(v.z(), 0.0) << "vertex " << i << " step " << n;
      const double x_error = std::fabs(x.y() - x0.y() - closed_x);
      const double v_error = std::fabs(v.y() - closed_v);
      ASSERT_LE(x_error, x_bound) << "vertex " << i << " step " << n;
      ASSERT_LE(v_error, v_bound) << "vertex " << i << " step " << n;
      position_ratio = std::max(position_ratio, x_error / x_bound);
      velocity_ratio = std::max(velocity_ratio, v_error / v_bound);
    }
  }
  RecordProperty("position_error_over_bound", clothcmp::format_double(position_ratio));
  RecordProperty("velocity_error_over_bound", clothcmp::format_double(velocity_ratio));
  // The closed form differs from the parabola by g t dt / 2 (4.9e-3 m/2700 here); the
  // test sees it, so it would catch an integrator following the parabola instead.
  const double t = steps * dt;
  EXPECT_NEAR(run.state.position[0].y() - 1.0 - 0.5 * g * t * t, 0.5 * g * t * dt,
              1e-6 * std::fabs(0.5 * g * t * dt));
}

// The damping law's factor scales the velocity before the prediction: from rest, the
// second step moves by keep g dt^2 + g dt^2 (20 % per step here).
TEST(XpbdFreeFall, DampingScalesVelocityBeforePrediction) {
  clothcmp::SceneDef scene = free_fall_scene();
  scene.cloth.damping = 20.0;
  Sim run(clothcmp::build_model(scene), xpbd_options(scene, scene.steps_per_frame()));
  const double keep = run.setup.velocity_keep;
  ASSERT_NEAR(keep, 0.8, 1e-15);
  ASSERT_TRUE(run.steps(2));
  const double gdt2 = run.model.gravity.y() * run.setup.dt * run.setup.dt;
  // Two roundings of numbers near 1 at each of two steps: 4 ulp(1) = 8.9e-16.
  EXPECT_NEAR(run.state.position[0].y() - 1.0, gdt2 + (keep * gdt2 + gdt2), 1e-15);
}

// 3. Energy at zero damping on the oscillating cloth over 30 s (about 22 periods) at the
// scene's step. For a linear constraint one XPBD projection is exactly a backward Euler
// step of its spring, x - L = (x* - L) alpha_tilde / (w + alpha_tilde), which never
// amplifies a mode and damps one of frequency omega at about omega^2 dt / 2 per second:
// up to 27 1/s for the cloth's stiffest (385 rad/s), 0.004 1/s for the swing itself.
// Measured: the total never exceeds E(0) (its largest E - E(0) is -2.4e-4 J, after the
// first step); the springs' ringing is damped away, 84 J of the 88 J peak kinetic energy
// over the 30 s (5.9 J in the first second; symplectic Euler stays within 0.63 J), while
// the cloth keeps swinging with up to 14.3 J of kinetic energy in the last 1.4 s (one
// period). Bounds: a gain of at most 0.1 % of the peak kinetic energy; a late kinetic
// energy of at least 5 % of it, so a solver that froze the cloth would fail.
TEST(XpbdEnergy, DoesNotGrowAtZeroDamping) {
  const clothcmp::SceneDef scene = oscillating_cloth::scene();
  oscillating_cloth::Run run(
      scene, oscillating_cloth::options(scene, Integrator::xpbd, scene.steps_per_frame()),
      oscillating_cloth::Start::cs184);
  const double initial = run.energies().total();
  const long steps = std::lround(30.0 / run.setup.dt);
  const long last_period = std::lround(1.4 / run.setup.dt);
  double gain = -std::numeric_limits<double>::infinity();  // J, max of E(t) - E(0)
  double peak_kinetic = 0.0, late_kinetic = 0.0;           // J, over the run and its last 1.4 s
  for (long n = 1; n <= steps; ++n) {
    mycloth::step(run.model, run.setup, run.state);
    ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
    const clothcmp::Energies e = run.energies();
    gain = std::max(gain, e.total() - initial);
    peak_kinetic = std::max(peak_kinetic, e.kinetic);
    if (n > steps - last_period) late_kinetic = std::max(late_kinetic, e.kinetic);
  }
  const double change = run.energies().total() - initial;
  RecordProperty("largest_gain_J", clothcmp::format_double(gain));
  RecordProperty("final_change_J", clothcmp::format_double(change));
  RecordProperty("peak_kinetic_J", clothcmp::format_double(peak_kinetic));
  RecordProperty("late_kinetic_J", clothcmp::format_double(late_kinetic));
  EXPECT_LE(gain, 1e-3 * peak_kinetic);
  EXPECT_GT(late_kinetic, 0.05 * peak_kinetic);
}

// 4a. One vertical spring hanging from a pin: at rest, m g = k stretch. For one
// constraint the rest state of a step is exact at any step: x* = x + g dt^2 comes back
// to x iff w (C + g dt^2) / (w + alpha_tilde) = g dt^2, i.e. C = m g alpha = m g / k.
// The same holds with more passes (the multipliers add up to the same balance).
// Measured worst relative error after 2 s: 4.5e-12 (what is left of the settling, which
// decays as exp(-13.5 t)); bound 1e-9.
TEST(XpbdSag, SingleSpringStretchIsMgOverK) {
  double worst = 0.0;
  for (int iterations : {1, 4}) {
    for (int steps_per_frame : {30, 120}) {
      clothcmp::SceneDef scene;
      scene.cloth.num_width_points = 1;
      scene.cloth.num_height_points = 2;
      scene.cloth.density = 1.0;  // 0.5 kg: a stretch of about 1 mm at 5000 N/m
      clothcmp::Model model = hanging_model(scene);
      ASSERT_EQ(model.springs.size(), 1u);
      Sim run(std::move(model), xpbd_options(scene, steps_per_frame, iterations));
      ASSERT_TRUE(run.steps(step_count(run.setup.options, 2.0)));
      const clothcmp::Spring& s = run.model.springs[0];
      const double stretch =
          (run.state.position[s.a] - run.state.position[s.b]).norm() - s.rest_length;
      const int free = run.model.pinned[s.a] ? s.b : s.a;
      const double expected =
          run.model.mass[free] * std::fabs(run.model.gravity.y()) / run.model.kind_stiffness[0];
      EXPECT_NEAR(stretch / expected, 1.0, 1e-9)
          << iterations << " passes, " << steps_per_frame << " steps per frame";
      worst = std::max(worst, std::fabs(stretch / expected - 1.0));
    }
  }
  RecordProperty("worst_relative_error", clothcmp::format_double(worst));
}

// 4b. A 5 x 5 cloth hanging from its top row: at rest each free vertex's spring forces
// (the force-based integrators' Hooke springs) should cancel its weight. Where springs
// meet, one Gauss-Seidel pass balances them only up to the terms w k dt^2 of the step
// (alpha_tilde dominates the denominator by 1 / (w k dt^2) = 350 at 30 steps per frame),
// so the residual vanishes as dt^2. Measured: worst residual / (m g) = 1.83e-2 at 30
// steps per frame, 1.14e-3 at 120 (order 2.00 over the two halvings).
TEST(XpbdSag, ClothForceBalanceErrorVanishesAsDtSquared) {
  const auto residual = [](int steps_per_frame) {
    clothcmp::SceneDef scene;
    scene.cloth.width = 0.2;
    scene.cloth.height = 0.2;
    scene.cloth.num_width_points = 5;
    scene.cloth.num_height_points = 5;
    Sim run(hanging_model(scene), xpbd_options(scene, steps_per_frame));
    EXPECT_TRUE(run.steps(step_count(run.setup.options, 3.0)));
    std::vector<Vec3> force(run.model.vertex_count(), Vec3::Zero());
    mycloth::add_spring_forces(run.model, run.state.position, force);
    double worst = 0.0;
    for (int i = 0; i < run.model.vertex_count(); ++i) {
      if (run.model.pinned[i]) continue;
      const Vec3 weight = run.model.mass[i] * run.model.gravity;
      worst = std::max(worst, (force[i] + weight).norm() / weight.norm());
    }
    return worst;
  };
  const double coarse = residual(30), fine = residual(120);
  RecordProperty("residual_30", clothcmp::format_double(coarse));
  RecordProperty("residual_120", clothcmp::format_double(fine));
  EXPECT_NEAR(0.5 * std::log2(coarse / fine), 2.0, 0.3);
  EXPECT_LT(fine, 2e-3);
}

clothcmp::SceneDef scene_file(const std::string& path) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + path);
}

// 5. The canonical sphere drape with xpbd, for its first second: the fall, the impact
// at 0.35 s and the swing of the skirt. Sphere collisions move a point between its
// previous position and the surface (friction 0.3), a chord that cuts into the sphere;
// measured deepest 0.11 mm (at 0.66 s; over the full 3 s no deeper). Bound: 1 mm.
TEST(XpbdDrape, NoVertexMoreThanOneMillimetreInsideTheSphere) {
  const clothcmp::SceneDef scene = scene_file("drape_sphere.json");
  ASSERT_EQ(scene.spheres.size(), 1u);
  const oscillating_cloth::SphereDrape drape = oscillating_cloth::sphere_drape(
      scene, xpbd_options(scene, scene.steps_per_frame()), 1.0, scene.steps_per_frame());
  ASSERT_FALSE(drape.failed) << drape.reason;
  RecordProperty("deepest_m", clothcmp::format_double(drape.deepest));
  EXPECT_LT(drape.deepest, 1e-3);
  // It did reach the sphere: the lowest point is below the sphere's top (0.4 m).
  double lowest = 1.0;
  for (const Vec3& x : drape.run.state.position) lowest = std::min(lowest, x.y());
  EXPECT_LT(lowest, scene.spheres[0].origin.y() + scene.spheres[0].radius);
}

// 6. Pins never move, bit for bit, and have zero velocity: CS184's pinned2 as it loads
// (self-collision on), and pinned4 with everything around its pins that could push them:
// self-collision within reach (thickness raised above the grid spacing), a sphere
// holding pin (0, 0) inside it, and a plane just below all four that every free vertex
// crosses at once. Constraints between a pin and a free vertex move only the free one.
TEST(XpbdPins, StayExactlyPut) {
  std::vector<clothcmp::SceneDef> scenes = {scene_file("cs184/pinned2.json"),
                                            scene_file("cs184/pinned4.json")};
  ASSERT_TRUE(scenes[0].mycloth.self_collision && scenes[1].mycloth.self_collision);
  scenes[1].cloth.thickness = 0.015;
  scenes[1].spheres.push_back({Vec3(0.0, 1.0, 0.0), 0.05, 0.3});
  scenes[1].planes.push_back({Vec3(0.0, 0.999, 0.0), Vec3::UnitY(), 0.5});
  for (const clothcmp::SceneDef& scene : scenes) {
    Sim run(clothcmp::build_model(scene), xpbd_options(scene, scene.steps_per_frame()));
    ASSERT_FALSE(run.model.pinned_indices.empty());
    for (int s = 1; s <= 150; ++s) {
      ASSERT_TRUE(run.steps(1));
      for (const int i : run.model.pinned_indices) {
        const Vec3& x0 = run.model.initial_positions[i];
        ASSERT_EQ(run.state.position[i], x0) << "vertex " << i << " step " << s;
        ASSERT_EQ(run.state.previous_position[i], x0) << "vertex " << i << " step " << s;
        ASSERT_EQ(run.state.velocity[i], Vec3::Zero()) << "vertex " << i << " step " << s;
      }
    }
    // The free cloth did move (in 150 steps it falls 1.5 cm, or rests on the plane).
    EXPECT_GT(max_distance(run.state.position, run.model.initial_positions), 5e-3);
  }
}

// Same input, same output, bit for bit: two runs of the sphere drape (at 25 x 25) with
// self-collision and two passes per step, and one State copied mid-run (the copy shares
// the workspace pointer; each step resets the multipliers, so sharing changes nothing).
TEST(XpbdDeterminism, RunsRepeatBitForBit) {
  clothcmp::SceneDef scene = scene_file("drape_sphere.json");
  scene.cloth.num_width_points = 25;
  scene.cloth.num_height_points = 25;
  scene.mycloth.self_collision = true;
  const mycloth::Options options = xpbd_options(scene, scene.steps_per_frame(), 2);
  Sim a(clothcmp::build_model(scene), options);
  Sim b(clothcmp::build_model(scene), options);
  ASSERT_TRUE(a.steps(100));
  ASSERT_TRUE(b.steps(50));
  mycloth::State copy = b.state;
  ASSERT_TRUE(b.steps(50));
  for (int s = 0; s < 50; ++s) mycloth::step(b.model, b.setup, copy);
  EXPECT_EQ(a.state.position, b.state.position);
  EXPECT_EQ(a.state.velocity, b.state.velocity);
  EXPECT_EQ(a.state.position, copy.position);
  EXPECT_EQ(a.state.velocity, copy.velocity);
}

// Numerical trouble stops the run with a reason instead of throwing: a spring of zero
// length (its direction is undefined), and a non-finite position. The integrator is
// called alone, as step() would, so the figures are its own.
TEST(XpbdFailure, ZeroLengthSpringStopsTheStep) {
  clothcmp::SceneDef scene;
  scene.cloth.num_width_points = 3;
  scene.cloth.num_height_points = 3;
  scene.mycloth.self_collision = false;
  clothcmp::Model model = clothcmp::build_model(scene);
  model.initial_positions[1] = model.initial_positions[0];  // the first spring: 1 to 0
  Sim run(std::move(model), xpbd_options(scene, scene.steps_per_frame()));
  EXPECT_NO_THROW(mycloth::integrate_xpbd(run.model, run.setup, run.state));
  EXPECT_TRUE(run.state.failure.failed);
  EXPECT_EQ(run.state.failure.time, 0.0);
  EXPECT_EQ(run.state.failure.vertex, 1);
  EXPECT_EQ(run.state.failure.reason, "xpbd: spring of zero length");
  // Through step(), the run stops and stays stopped.
  Sim again(run.model, run.setup.options);
  EXPECT_NO_THROW(mycloth::step(again.model, again.setup, again.state));
  EXPECT_TRUE(again.state.failure.failed);
  const std::vector<Vec3> frozen = again.state.position;
  mycloth::step(again.model, again.setup, again.state);
  EXPECT_EQ(again.state.position, frozen);
}

TEST(XpbdFailure, NonFinitePositionStopsTheStep) {
  clothcmp::SceneDef scene;
  scene.cloth.num_width_points = 3;
  scene.cloth.num_height_points = 3;
  scene.mycloth.self_collision = false;
  Sim run(clothcmp::build_model(scene), xpbd_options(scene, scene.steps_per_frame()));
  ASSERT_TRUE(run.steps(5));
  run.state.velocity[4].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NO_THROW(mycloth::integrate_xpbd(run.model, run.setup, run.state));
  EXPECT_TRUE(run.state.failure.failed);
  EXPECT_EQ(run.state.failure.time, run.state.time);
  EXPECT_EQ(run.state.failure.vertex, 4);  // its first spring in the model's order: 4 to 3
  EXPECT_EQ(run.state.failure.reason, "xpbd: non-finite position");
}

}  // namespace
