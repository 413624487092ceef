// Verlet integration: free fall from rest follows the closed form of CS184's Verlet
// recurrence, x_n = x0 + g dt^2 n(n+1)/2, and stays within g t dt / 2 of the parabola.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;

// A cloth with every spring kind disabled, no damping, no colliders, no self-collision:
// every vertex falls on its own. The deformation cap still runs (as in CS184) but never
// acts: all vertices fall by exactly the same amounts, so no spring changes length.
clothcmp::SceneDef free_fall_scene() {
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

TEST(FreeFall, MatchesVerletClosedFormAndParabola) {
  const clothcmp::SceneDef scene = free_fall_scene();
  const clothcmp::Model model = clothcmp::build_model(scene);
  ASSERT_TRUE(model.spheres.empty() && model.planes.empty());
  const mycloth::Options options = mycloth::options_from(scene);
  ASSERT_TRUE(options.deformation_cap);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);

  const double dt = model.dt;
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
    EXPECT_NEAR(state.position[i].y(), 1.0 + model.gravity.y() * model.dt * model.dt, 4e-16)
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
  const double gdt2 = model.gravity.y() * model.dt * model.dt;
  EXPECT_NEAR(state.position[0].y() - 1.0, gdt2 + 0.8 * gdt2 + gdt2, 1e-15);
}

}  // namespace
