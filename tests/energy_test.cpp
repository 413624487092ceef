// Energies and per-frame figures (core/energy.h) on a hand-built 3-vertex state whose
// values are worked out by hand below.
#include "core/energy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace clothcmp {
namespace {

// Three points at height 1: x0 = (0,1,0), x1 = (4,1,0), x2 = (4,1,3), so
// |x1 - x0| = 4, |x2 - x1| = 3, |x2 - x0| = 5.
Model three_vertex_model() {
  Model model;
  model.nw = 3;
  model.nh = 1;
  model.initial_positions = {Vec3(0, 1, 0), Vec3(4, 1, 0), Vec3(4, 1, 3)};
  model.mass = {1.0, 2.0, 3.0};
  model.inverse_mass = {1.0, 0.5, 1.0 / 3.0};
  model.pinned = {0, 0, 0};
  model.springs = {{0, 1, 3.0, SpringKind::structural},  // stretched by 1
                   {1, 2, 4.0, SpringKind::shearing},    // compressed by 1
                   {0, 2, 4.5, SpringKind::bending}};    // stretched by 0.5
  model.kind_enabled = {true, true, true};
  model.kind_stiffness = {100.0, 200.0, 40.0};
  model.gravity = Vec3(0, -10, 0);
  return model;
}

const std::vector<Vec3> kVelocities = {Vec3(1, 0, 0), Vec3(0, 2, 0), Vec3(1, 1, 1)};

TEST(Energy, HandComputedValues) {
  const Model model = three_vertex_model();
  const std::vector<Vec3>& x = model.initial_positions;
  // 1/2 (1 * 1 + 2 * 4 + 3 * 3) = 9
  EXPECT_DOUBLE_EQ(kinetic_energy(model, kVelocities), 9.0);
  // -sum m g.x = (1 + 2 + 3) * 10 * 1 = 60
  EXPECT_DOUBLE_EQ(gravitational_energy(model, x), 60.0);
  // 1/2 (100 * 1^2 + 200 * 1^2 + 40 * 0.5^2) = 50 + 100 + 5
  EXPECT_DOUBLE_EQ(elastic_energy(model, x), 155.0);
  const Energies e = energies(model, x, kVelocities);
  EXPECT_DOUBLE_EQ(e.kinetic, 9.0);
  EXPECT_DOUBLE_EQ(e.gravitational, 60.0);
  EXPECT_DOUBLE_EQ(e.elastic, 155.0);
  EXPECT_DOUBLE_EQ(e.total(), 224.0);
}

TEST(Energy, DisabledKindHasNoElasticEnergy) {
  Model model = three_vertex_model();
  model.kind_enabled[static_cast<int>(SpringKind::shearing)] = false;
  EXPECT_DOUBLE_EQ(elastic_energy(model, model.initial_positions), 55.0);
  model.kind_enabled = {false, false, false};
  EXPECT_EQ(elastic_energy(model, model.initial_positions), 0.0);
}

TEST(Energy, GravityFollowsItsDirection) {
  Model model = three_vertex_model();
  model.gravity = Vec3(2, 0, 0);  // -sum m g.x = -(2 * 2 * 4 + 3 * 2 * 4) = -40
  EXPECT_DOUBLE_EQ(gravitational_energy(model, model.initial_positions), -40.0);
}

TEST(StateFigures, MinHeightAndStrain) {
  Model model = three_vertex_model();
  std::vector<Vec3> x = model.initial_positions;
  x[1].y() = 0.25;  // |x1 - x0| = sqrt(16 + 0.5625), |x2 - x1| = sqrt(9 + 0.5625)
  StateFigures f = state_figures(model, x);
  EXPECT_DOUBLE_EQ(f.min_height, 0.25);
  EXPECT_DOUBLE_EQ(f.max_strain, std::sqrt(16.5625) / 3.0 - 1.0);  // the structural spring
  EXPECT_EQ(f.max_penetration, 0.0);                               // no colliders

  // Disabled kinds do not count: without structural, the bending spring's 5/4.5 - 1.
  model.kind_enabled[static_cast<int>(SpringKind::structural)] = false;
  f = state_figures(model, model.initial_positions);
  EXPECT_DOUBLE_EQ(f.max_strain, 5.0 / 4.5 - 1.0);
  EXPECT_DOUBLE_EQ(f.min_height, 1.0);
}

TEST(StateFigures, PenetrationOfSpheresAndPlanes) {
  Model model = three_vertex_model();
  const std::vector<Vec3>& x = model.initial_positions;

  // x0 is 1 from the origin: 1.5 - 1 = 0.5 deep; x1, x2 are outside.
  model.spheres = {{Vec3(0, 0, 0), 1.5, 0.0}};
  EXPECT_DOUBLE_EQ(state_figures(model, x).max_penetration, 0.5);
  EXPECT_DOUBLE_EQ(sphere_penetration(model.spheres[0], x[0]), 0.5);
  EXPECT_DOUBLE_EQ(sphere_penetration(model.spheres[0], x[1]), 1.5 - std::sqrt(17.0));

  // A sphere that contains nothing adds nothing.
  model.spheres = {{Vec3(10, 10, 10), 1.0, 0.0}};
  EXPECT_EQ(state_figures(model, x).max_penetration, 0.0);

  // Plane y = 1.2 facing up: every point 0.2 below.
  model.spheres.clear();
  model.planes = {{Vec3(0, 1.2, 0), Vec3::UnitY(), 0.0}};
  EXPECT_NEAR(state_figures(model, x).max_penetration, 0.2, 1e-15);
  // Plane y = 0.25 facing up: every point above, none inside.
  model.planes = {{Vec3(0, 0.25, 0), Vec3::UnitY(), 0.0}};
  EXPECT_EQ(state_figures(model, x).max_penetration, 0.0);
  // Tilted plane through the origin, normal -(0, 1, 1)/sqrt 2: x2 is deepest, (1 + 3)/sqrt 2.
  model.planes = {{Vec3::Zero(), Vec3(0, -1, -1).normalized(), 0.0}};
  EXPECT_NEAR(state_figures(model, x).max_penetration, 4.0 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(plane_penetration(model.planes[0], x[0]), 1.0 / std::sqrt(2.0), 1e-15);

  // Several colliders: the deepest of all.
  model.spheres = {{Vec3(0, 0, 0), 1.5, 0.0}};
  model.planes.push_back({Vec3(0, 1.2, 0), Vec3::UnitY(), 0.0});
  EXPECT_NEAR(state_figures(model, x).max_penetration, 4.0 / std::sqrt(2.0), 1e-15);
}

}  // namespace
}  // namespace clothcmp
