// The verlet integrator: free fall from rest follows the closed form of CS184's Verlet
// recurrence, x_n = x0 + g dt^2 n(n+1)/2, and stays within g t dt / 2 of the parabola;
// on the oscillating cloth (tests/oscillating_cloth.h) it converges at second order and
// keeps the energy bounded; it drapes the sphere without sinking into it.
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
#include "mycloth/mycloth.h"
#include "tests/oscillating_cloth.h"

namespace {

using clothcmp::Vec3;

using oscillating_cloth::free_fall_scene;

TEST(FreeFall, MatchesVerletClosedFormAndParabola) {
  const clothcmp::SceneDef scene = free_fall_scene();
  const clothcmp::Model model = clothcmp::build_model(scene);
  ASSERT_TRUE(model.spheres.empty() && model.planes.empty());
  const mycloth::Options options = mycloth::options_from(scene);
  ASSERT_TRUE(options.deformation_cap);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);

  const double dt = setup.dt;
  ASSERT_EQ(dt, scene.step_dt());
  const double g = model.gravity.y();
  const double eps = std::numeric_limits<double>::epsilon();
  const int steps = 2700;  // 1 s: the cloth falls 4.9 m
  for (int n = 1; n <= steps; ++n) {
    mycloth::step(model, setup, state);
    ASSERT_FALSE(state.failure.failed);
    const double t = n * dt;
    ASSERT_NEAR(state.time, t, 4 * eps * t);
    const double closed_form = 0.5 * g * dt * dt * n * (n + 1.0);
    const double parabola = 0.5 * g * t * t;
    // Rounding: each step rounds x (|x| <= 1 + |closed_form|) to ~eps, and a rounding
    // error made at step k carries on as a velocity error, growing by (n - k) until
    // step n: worst case n^2/2 eps |x|, stated as n^2 eps (1 + |closed form|).
    const double rounding = n * (n + 1.0) * eps * (1.0 + std::fabs(closed_form));
    for (int i = 0; i < model.vertex_count(); ++i) {
      const Vec3& x0 = model.initial_positions[i];
      const Vec3& x = state.position[i];
      // Gravity is along y only: x and z are untouched, bit for bit.
      ASSERT_EQ(x.x(), x0.x()) << "vertex " << i << " step " << n;
      ASSERT_EQ(x.z(), x0.z()) << "vertex " << i << " step " << n;
      ASSERT_NEAR(x.y() - x0.y(), closed_form, rounding) << "vertex " << i << " step " << n;
      // Verlet trails the parabola by exactly g t dt / 2.
      ASSERT_LE(std::fabs(x.y() - x0.y() - parabola), 0.5 * std::fabs(g) * t * dt + rounding)
          << "vertex " << i << " step " << n;
    }
  }
  // The figure the bound allows, and the one reached, relative to the distance fallen.
  const double fallen = 0.5 * std::fabs(g) * dt * dt * steps * (steps + 1.0);
  const double error = std::fabs(state.position[0].y() - 1.0 + fallen);
  RecordProperty("relative_error", clothcmp::format_double(error / fallen));
  EXPECT_LT(error / fallen, 1e-9);
  // The lag behind the parabola is really there (the test would not see a wrong
  // integrator that happened to follow the parabola instead).
  const double t = steps * dt;
  EXPECT_NEAR(state.position[0].y() - 1.0 - 0.5 * g * t * t, 0.5 * g * t * dt,
              1e-3 * std::fabs(0.5 * g * t * dt));
}

// Starting at rest, the first step moves by exactly g dt^2 (velocity term zero).
TEST(FreeFall, FirstStepIsGDtSquared) {
  const clothcmp::SceneDef scene = free_fall_scene();
  const clothcmp::Model model = clothcmp::build_model(scene);
  const mycloth::Options options = mycloth::options_from(scene);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  mycloth::step(model, setup, state);
  for (int i = 0; i < model.vertex_count(); ++i) {
    EXPECT_NEAR(state.position[i].y(), 1.0 + model.gravity.y() * setup.dt * setup.dt, 4e-16)
        << "vertex " << i;
    EXPECT_EQ(state.previous_position[i], model.initial_positions[i]);
  }
}

// Damping d per cent removes d/100 of the velocity term every step: after a first step
// from rest, the second displacement is (1 - d/100) g dt^2 + g dt^2.
TEST(Damping, ScalesVelocityTerm) {
  clothcmp::SceneDef scene = free_fall_scene();
  scene.cloth.damping = 20.0;
  const clothcmp::Model model = clothcmp::build_model(scene);
  const mycloth::Options options = mycloth::options_from(scene);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  mycloth::step(model, setup, state);
  mycloth::step(model, setup, state);
  const double gdt2 = model.gravity.y() * setup.dt * setup.dt;
  EXPECT_NEAR(state.position[0].y() - 1.0, gdt2 + 0.8 * gdt2 + gdt2, 1e-15);
}

// Against a run at 960 steps per frame (32 times finer; its own truncation error is
// 1/1024 of the coarsest run's, and its rounding, ~n^1.5 eps over 17280 steps, ~1e-10 m),
// at 0.2 s, when the cloth has swung about 0.2 m down. With the Taylor start (at rest at
// t = 0) Verlet is second order. Measured: errors 7.27e-7, 1.81e-7 and 4.47e-8 m at 30,
// 60 and 120 steps per frame, ratios 4.01 and 4.06, orders 2.005 and 2.020. Bounds: each
// order within 0.3 of 2, i.e. an error ratio between 3.2 and 4.9 per halving (first
// order gives 2), and the error at the scene's step under 2e-6 m (2.75 times the figure).
TEST(VerletConvergence, SecondOrderOnTheOscillatingCloth) {
  const oscillating_cloth::Convergence c = oscillating_cloth::convergence(
      clothcmp::Integrator::verlet, oscillating_cloth::Start::taylor, 960, 0.2);
  for (int k = 0; k < 3; ++k) {
    RecordProperty("error_" + std::to_string(30 << k), clothcmp::format_double(c.error[k]));
  }
  RecordProperty("order_30_60", clothcmp::format_double(c.order[0]));
  RecordProperty("order_60_120", clothcmp::format_double(c.order[1]));
  EXPECT_GT(c.error[2], 0.0);  // the runs differ at all
  EXPECT_NEAR(c.order[0], 2.0, 0.3);
  EXPECT_NEAR(c.order[1], 2.0, 0.3);
  EXPECT_LT(c.error[0], 2e-6);
}

// CS184's start (x_prev = x0: at rest half a step before t = 0) puts an O(dt) error of
// g dt / 2 into the initial velocity (the free-fall test above sees the same g t dt / 2
// lag), so the run as mycloth makes it is first order overall. Measured: errors 3.78e-4,
// 1.83e-4 and 8.54e-5 m, orders 1.047 and 1.100: 500 times the Taylor start's error at
// the scene's step. This is why the test above starts its runs itself.
TEST(VerletConvergence, Cs184StartIsFirstOrder) {
  const oscillating_cloth::Convergence c = oscillating_cloth::convergence(
      clothcmp::Integrator::verlet, oscillating_cloth::Start::cs184, 960, 0.2);
  RecordProperty("order_30_60", clothcmp::format_double(c.order[0]));
  EXPECT_NEAR(c.order[0], 1.0, 0.3);
  EXPECT_NEAR(c.order[1], 1.0, 0.3);
  EXPECT_GT(c.error[0], 1e-4);
}

// Zero damping, 30 s (about 22 periods of the swing) at the scene's step: Verlet is
// symplectic, so the total energy (kinetic from (x - x_prev)/dt, half a step behind)
// oscillates about its initial value and does not drift. Measured: peak kinetic energy
// 89.1 J; max |E - E0| 0.617 J (0.69 % of it); over the first and last 10 s, 0.510 and
// 0.617 J (windows of 5 s over 100 s stay within 0.46 to 0.73 J). Bounds: 1.5 % of the
// peak kinetic energy, and the last third within twice the first (a drift that reached
// the bound at 30 s would grow about threefold between them). Forward Euler on the same
// cloth and step is unstable: off by 453 J within 1 s.
TEST(VerletEnergy, BoundedAtZeroDamping) {
  const oscillating_cloth::EnergyRecord e =
      oscillating_cloth::energy_record(clothcmp::Integrator::verlet, 30.0);
  ASSERT_FALSE(e.failed);
  RecordProperty("relative_deviation", clothcmp::format_double(e.deviation / e.peak_kinetic));
  RecordProperty("peak_kinetic_J", clothcmp::format_double(e.peak_kinetic));
  RecordProperty("first_third_J", clothcmp::format_double(e.first_third));
  RecordProperty("last_third_J", clothcmp::format_double(e.last_third));
  EXPECT_GT(e.peak_kinetic, 50.0);  // it really swings
  EXPECT_LT(e.deviation, 0.015 * e.peak_kinetic);
  EXPECT_LT(e.last_third, 2.0 * e.first_third);
  const double forward_euler = oscillating_cloth::forward_euler_deviation(1.0);
  RecordProperty("forward_euler_J", clothcmp::format_double(forward_euler));
  EXPECT_GT(forward_euler, 0.015 * e.peak_kinetic);
}

// The sphere drape (scenes/drape_sphere.json, CS184's sphere scene without self-collision)
// checked after every step, not only at frames, for 1.5 s: the cloth meets the sphere at
// 0.51 s and sinks in deepest at 0.65 s. No vertex more than 1 mm inside: CS184's rule
// puts colliding points on the surface, and the cap after it pulls some back in a
// little; measured 0.112 mm deepest over the whole 3 s drape (at 0.65 s).
TEST(VerletDrape, NoVertexMoreThanAMillimetreInsideTheSphere) {
  const clothcmp::SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/drape_sphere.json");
  const clothcmp::Model model = clothcmp::build_model(scene);
  const mycloth::Options options = mycloth::options_from(scene);
  ASSERT_EQ(options.integrator, clothcmp::Integrator::verlet);
  ASSERT_EQ(model.spheres.size(), 1u);
  const oscillating_cloth::SphereDrape drape = oscillating_cloth::sphere_drape(scene, options, 1.5);
  ASSERT_FALSE(drape.failed) << drape.reason;
  RecordProperty("deepest_m", clothcmp::format_double(drape.deepest));
  EXPECT_GT(drape.deepest, 0.0);  // it did touch the sphere
  EXPECT_LT(drape.deepest, 1e-3);
}

}  // namespace
