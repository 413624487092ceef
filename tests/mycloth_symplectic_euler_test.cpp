// The symplectic_euler integrator (semi-implicit Euler, v += a dt then x += v dt): free
// fall follows its closed form to rounding; on the oscillating cloth
// (tests/oscillating_cloth.h) it converges at first order and keeps the energy bounded;
// it drapes the sphere without sinking into it; pinned vertices never move.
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

using clothcmp::Integrator;
using clothcmp::Vec3;

clothcmp::SceneDef scene_file(const std::string& name) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + name);
}

// The shared free-fall cloth, integrated by symplectic Euler. The deformation cap never
// acts, so no vertex's velocity is recomputed from its positions.
clothcmp::SceneDef free_fall_scene() {
  clothcmp::SceneDef scene = oscillating_cloth::free_fall_scene();
  scene.mycloth.integrator = Integrator::symplectic_euler;
  return scene;
}

// v_n = n g dt and x_n = x0 + dt sum_k v_k = x0 + g dt^2 n(n+1)/2: the same positions as
// CS184's Verlet from rest, g t dt / 2 ahead of the parabola.
TEST(SymplecticEulerFreeFall, MatchesItsClosedForm) {
  const clothcmp::SceneDef scene = free_fall_scene();
  const clothcmp::Model model = clothcmp::build_model(scene);
  const mycloth::Options options = mycloth::options_from(scene);
  ASSERT_EQ(options.integrator, Integrator::symplectic_euler);
  ASSERT_EQ(options.damping_percent, 0.0);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  ASSERT_EQ(setup.velocity_keep, 1.0);
  mycloth::State state = mycloth::make_state(model, options);
  ASSERT_EQ(state.velocity.size(), static_cast<std::size_t>(model.vertex_count()));

  const double dt = setup.dt;
  const double g = model.gravity.y();
  const double eps = std::numeric_limits<double>::epsilon();
  std::vector<Vec3> v(model.vertex_count());
  const int steps = 2700;  // 1 s
  for (int n = 1; n <= steps; ++n) {
    mycloth::step(model, setup, state);
    ASSERT_FALSE(state.failure.failed);
    const double velocity = n * g * dt;
    const double closed_form = 0.5 * g * dt * dt * n * (n + 1.0);
    // Rounding: v is a sum of n equal terms, each addition rounding to eps |v|; x adds
    // n rounded products, each error carried on unchanged: n eps |v| and, as in the
    // Verlet test, n^2 eps (1 + |closed form|) for x (the worst case, with room).
    const double v_rounding = 2.0 * n * eps * std::fabs(velocity);
    const double x_rounding = n * (n + 1.0) * eps * (1.0 + std::fabs(closed_form));
    mycloth::velocities(setup, state, v);
    for (int i = 0; i < model.vertex_count(); ++i) {
      const Vec3& x0 = model.initial_positions[i];
      const Vec3& x = state.position[i];
      ASSERT_EQ(x.x(), x0.x()) << "vertex " << i << " step " << n;
      ASSERT_EQ(x.z(), x0.z()) << "vertex " << i << " step " << n;
      ASSERT_NEAR(x.y() - x0.y(), closed_form, x_rounding) << "vertex " << i << " step " << n;
      ASSERT_EQ(v[i].x(), 0.0);
      ASSERT_EQ(v[i].z(), 0.0);
      ASSERT_NEAR(v[i].y(), velocity, v_rounding) << "vertex " << i << " step " << n;
      ASSERT_EQ(v[i], state.velocity[i]);  // velocities() gives the state's own
    }
  }
  // The first step exactly: v = g dt, x = x0 + g dt^2.
  mycloth::State first = mycloth::make_state(model, options);
  mycloth::step(model, setup, first);
  EXPECT_EQ(first.velocity[0].y(), g * dt);
  EXPECT_EQ(first.position[0].y(), model.initial_positions[0].y() + g * dt * dt);
  EXPECT_EQ(first.previous_position[0], model.initial_positions[0]);
}

// Against a run at 1920 steps per frame (64 times finer, whose own first-order error,
// 1/64 of the coarsest run's, moves the observed orders by at most 0.05), at 0.2 s.
// Measured: errors 3.85e-4, 1.89e-4 and 9.15e-5 m at 30, 60 and 120 steps per frame,
// orders 1.023 and 1.047. Bounds: each order within 0.3 of 1 (second order gives 2), the
// error at the scene's step between 1e-4 and 1e-3 m (the figure is 3.85e-4 m).
TEST(SymplecticEulerConvergence, FirstOrderOnTheOscillatingCloth) {
  const oscillating_cloth::Convergence c = oscillating_cloth::convergence(
      Integrator::symplectic_euler, oscillating_cloth::Start::cs184, 1920, 0.2);
  for (int k = 0; k < 3; ++k) {
    RecordProperty("error_" + std::to_string(30 << k), clothcmp::format_double(c.error[k]));
  }
  RecordProperty("order_30_60", clothcmp::format_double(c.order[0]));
  RecordProperty("order_60_120", clothcmp::format_double(c.order[1]));
  EXPECT_NEAR(c.order[0], 1.0, 0.3);
  EXPECT_NEAR(c.order[1], 1.0, 0.3);
  EXPECT_GT(c.error[0], 1e-4);
  EXPECT_LT(c.error[0], 1e-3);
}

// Zero damping, 30 s (about 22 periods of the swing) at the scene's step. Symplectic Euler
// is symplectic: the total energy (with the state's velocities, half a step out of phase
// with the positions) oscillates about its initial value without drifting. Measured: peak
// kinetic energy 89.1 J; max |E - E0| 0.668 J (0.75 %); over the first and last 10 s,
// 0.531 and 0.668 J (windows of 5 s over 100 s stay within 0.46 to 0.75 J). Bounds as for
// Verlet: 1.5 % of the peak kinetic energy, the last third within twice the first; forward
// Euler on the same cloth and step is off by 453 J within 1 s.
TEST(SymplecticEulerEnergy, BoundedAtZeroDamping) {
  const oscillating_cloth::EnergyRecord e =
      oscillating_cloth::energy_record(Integrator::symplectic_euler, 30.0);
  ASSERT_FALSE(e.failed);
  RecordProperty("relative_deviation", clothcmp::format_double(e.deviation / e.peak_kinetic));
  RecordProperty("peak_kinetic_J", clothcmp::format_double(e.peak_kinetic));
  RecordProperty("first_third_J", clothcmp::format_double(e.first_third));
  RecordProperty("last_third_J", clothcmp::format_double(e.last_third));
  EXPECT_GT(e.peak_kinetic, 50.0);
  EXPECT_LT(e.deviation, 0.015 * e.peak_kinetic);
  EXPECT_LT(e.last_third, 2.0 * e.first_third);
  const double forward_euler = oscillating_cloth::forward_euler_deviation(1.0);
  RecordProperty("forward_euler_J", clothcmp::format_double(forward_euler));
  EXPECT_GT(forward_euler, 0.015 * e.peak_kinetic);
}

// scenes/drape_sphere.json with integrator symplectic_euler, checked after every step for
// 1.5 s (contact from 0.51 s, deepest at 0.65 s). Colliding points go to the surface and
// get v = (x - x_prev) / dt; the cap can pull some back in a little. Measured: 0.112 mm
// deepest over the whole 3 s drape. Bound: 1 mm. At 1.5 s the cloth lies on the sphere:
// the vertex at its centre within 1 cm of the top.
TEST(SymplecticEulerDrape, NoVertexMoreThanAMillimetreInsideTheSphere) {
  clothcmp::SceneDef scene = scene_file("drape_sphere.json");
  scene.mycloth.integrator = Integrator::symplectic_euler;
  const clothcmp::Model model = clothcmp::build_model(scene);
  ASSERT_EQ(model.spheres.size(), 1u);
  const clothcmp::SphereDef& sphere = model.spheres[0];
  const oscillating_cloth::SphereDrape drape =
      oscillating_cloth::sphere_drape(scene, mycloth::options_from(scene), 1.5);
  ASSERT_FALSE(drape.failed) << drape.reason;
  RecordProperty("deepest_m", clothcmp::format_double(drape.deepest));
  EXPECT_GT(drape.deepest, 0.0);
  EXPECT_LT(drape.deepest, 1e-3);
  const int centre = model.index(model.nw / 2, model.nh / 2);
  EXPECT_NEAR(drape.run.state.position[centre].y(), sphere.origin.y() + sphere.radius, 0.01);
}

// Pinned vertices stay at their initial positions with zero velocity, bit for bit, under
// springs, self-collision (thickness raised so every pin has neighbours within reach),
// colliders around the pins and the cap.
TEST(SymplecticEulerPins, PinnedVerticesNeverMove) {
  clothcmp::SceneDef scene = scene_file("cs184/pinned4.json");
  scene.mycloth.integrator = Integrator::symplectic_euler;
  scene.cloth.thickness = 0.015;
  scene.spheres.push_back({Vec3(0.0, 1.0, 0.0), 0.05, 0.3});  // contains pin (0, 0)
  scene.spheres.push_back({Vec3(0.5, 0.6, 0.5), 0.35, 0.5});  // under the sagging middle
  scene.planes.push_back({Vec3(0.0, 0.999, 0.0), Vec3::UnitY(), 0.5});
  const clothcmp::Model model = clothcmp::build_model(scene);
  ASSERT_EQ(model.pinned_indices.size(), 4u);
  const mycloth::Options options = mycloth::options_from(scene);
  ASSERT_TRUE(options.self_collision);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  std::vector<Vec3> v(model.vertex_count());
  for (int s = 1; s <= 300; ++s) {
    mycloth::step(model, setup, state);
    ASSERT_FALSE(state.failure.failed) << state.failure.reason;
    mycloth::velocities(setup, state, v);
    for (const int i : model.pinned_indices) {
      const Vec3& x0 = model.initial_positions[i];
      ASSERT_EQ(state.position[i], x0) << "pin " << i << " step " << s;
      ASSERT_EQ(state.previous_position[i], x0) << "pin " << i << " step " << s;
      ASSERT_EQ(v[i], Vec3::Zero()) << "pin " << i << " step " << s;
    }
  }
  double moved = 0.0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    moved = std::max(moved, (state.position[i] - model.initial_positions[i]).norm());
  }
  EXPECT_GT(moved, 0.01);  // the rest of the cloth did move
}

}  // namespace
