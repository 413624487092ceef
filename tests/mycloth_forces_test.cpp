// Force stage: spring forces are minus the gradient of clothcmp::elastic_energy; the
// batched, vectorised stage sums the same terms as the plain per-spring loop; a disabled
// spring kind contributes nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;

// A small cloth with every kind of spring, no pins, no colliders.
clothcmp::SceneDef grid_scene(int nw, int nh) {
  clothcmp::SceneDef scene;
  scene.cloth.num_width_points = nw;
  scene.cloth.num_height_points = nh;
  scene.mycloth.self_collision = false;
  return scene;
}

// Initial positions each moved by up to `amount` per axis, so springs are stretched,
// compressed and turned.
std::vector<Vec3> perturbed(const clothcmp::Model& model, double amount, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> offset(-amount, amount);
  std::vector<Vec3> x = model.initial_positions;
  for (Vec3& p : x) p += Vec3(offset(rng), offset(rng), offset(rng));
  return x;
}

std::vector<Vec3> spring_forces(const clothcmp::Model& model, const std::vector<Vec3>& x) {
  std::vector<Vec3> force(x.size(), Vec3::Zero());
  mycloth::add_spring_forces(model, x, force);
  return force;
}

// Per vertex, the sum of the magnitudes of the terms that make up its force (gravity and
// every enabled incident spring): the scale of its rounding error.
std::vector<double> force_scale(const clothcmp::Model& model, const std::vector<Vec3>& x) {
  std::vector<double> scale(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) scale[i] = (model.mass[i] * model.gravity).norm();
  for (const clothcmp::Spring& s : model.springs) {
    const double f = std::fabs(model.stiffness(s) * ((x[s.a] - x[s.b]).norm() - s.rest_length));
    scale[s.a] += f;
    scale[s.b] += f;
  }
  return scale;
}

// The force stage's output for positions x.
std::vector<Vec3> stage_forces(const clothcmp::Model& model, const std::vector<Vec3>& x) {
  const mycloth::Options options;
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  state.position = x;
  mycloth::accumulate_forces(model, setup, state);
  return state.force;
}

struct KindsCase {
  bool structural, shearing, bending;
};

std::string kinds_name(const ::testing::TestParamInfo<KindsCase>& info) {
  std::string name;
  if (info.param.structural) name += "Structural";
  if (info.param.shearing) name += "Shearing";
  if (info.param.bending) name += "Bending";
  return name;
}

class ForceGradient : public ::testing::TestWithParam<KindsCase> {};

// Central differences: error O(h^2 E''') + O(eps E / h). With h = 1e-6 m, springs of
// ~0.25 m, ks = 5000 N/m and forces of ~100 N, both terms are below 1e-6 N; the bound is
// 1e-6 relative to the largest force, far below any real error (a sign, a factor 2, a
// missing spring).
TEST_P(ForceGradient, ElasticForceIsMinusEnergyGradient) {
  clothcmp::SceneDef scene = grid_scene(5, 4);
  scene.cloth.enable_structural = GetParam().structural;
  scene.cloth.enable_shearing = GetParam().shearing;
  scene.cloth.enable_bending = GetParam().bending;
  const clothcmp::Model model = clothcmp::build_model(scene);
  std::vector<Vec3> x = perturbed(model, 0.05, 7);
  const std::vector<Vec3> force = spring_forces(model, x);

  double largest = 0.0;
  for (const Vec3& f : force) largest = std::max(largest, f.cwiseAbs().maxCoeff());
  ASSERT_GT(largest, 1.0);  // the perturbation really stretches springs

  constexpr double h = 1e-6;
  for (std::size_t i = 0; i < x.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const double saved = x[i][axis];
      x[i][axis] = saved + h;
      const double plus = clothcmp::elastic_energy(model, x);
      x[i][axis] = saved - h;
      const double minus = clothcmp::elastic_energy(model, x);
      x[i][axis] = saved;
      const double gradient = (plus - minus) / (2.0 * h);
      EXPECT_NEAR(force[i][axis], -gradient, 1e-6 * largest) << "vertex " << i << " axis " << axis;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, ForceGradient,
                         ::testing::Values(KindsCase{true, true, true},
                                           KindsCase{false, true, true},
                                           KindsCase{true, false, true},
                                           KindsCase{true, true, false}),
                         kinds_name);

class BatchedForces : public ::testing::TestWithParam<KindsCase> {};

// The batched stage groups terms by grid direction, add_spring_forces spring by spring;
// each vertex sums at most 13 terms, so they differ by a few ulp of the terms' scale.
// 1e-12 of that scale leaves a wide margin for rounding and none for a wrong term.
TEST_P(BatchedForces, EqualPerSpringForcesPlusGravity) {
  for (const auto& [nw, nh] : {std::array{50, 50}, std::array{7, 3}, std::array{2, 9}}) {
    clothcmp::SceneDef scene = grid_scene(nw, nh);
    scene.cloth.enable_structural = GetParam().structural;
    scene.cloth.enable_shearing = GetParam().shearing;
    scene.cloth.enable_bending = GetParam().bending;
    scene.cloth.pinned = {{0, 0}};
    const clothcmp::Model model = clothcmp::build_model(scene);
    const std::vector<Vec3> x = perturbed(model, 0.3 / nw, 11);
    std::vector<Vec3> expected = spring_forces(model, x);
    for (std::size_t i = 0; i < x.size(); ++i) expected[i] += model.mass[i] * model.gravity;
    const std::vector<Vec3> actual = stage_forces(model, x);
    const std::vector<double> scale = force_scale(model, x);
    for (std::size_t i = 0; i < x.size(); ++i) {
      EXPECT_LE((actual[i] - expected[i]).norm(), 1e-12 * scale[i])
          << nw << "x" << nh << " vertex " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, BatchedForces,
                         ::testing::Values(KindsCase{true, true, true},
                                           KindsCase{false, true, true},
                                           KindsCase{true, false, true},
                                           KindsCase{true, true, false},
                                           KindsCase{false, false, true}),
                         kinds_name);

// With every kind disabled, the stage leaves exactly gravity, however stretched the cloth.
TEST(DisabledKinds, NoSpringsLeaveExactlyGravity) {
  clothcmp::SceneDef scene = grid_scene(6, 5);
  scene.cloth.enable_structural = false;
  scene.cloth.enable_shearing = false;
  scene.cloth.enable_bending = false;
  const clothcmp::Model model = clothcmp::build_model(scene);
  const std::vector<Vec3> x = perturbed(model, 0.1, 3);
  const std::vector<Vec3> force = stage_forces(model, x);
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_EQ(force[i], model.mass[i] * model.gravity) << "vertex " << i;
  }
  EXPECT_TRUE(mycloth::make_setup(model, mycloth::Options{}).force_batches.empty());
  for (const Vec3& f : spring_forces(model, x)) EXPECT_EQ(f, Vec3::Zero());
  EXPECT_EQ(clothcmp::elastic_energy(model, x), 0.0);
}

// Disabling one kind removes exactly that kind's Hooke forces (computed here spring by
// spring) and nothing else, in both the plain and the batched force code.
TEST(DisabledKinds, OneKindOffRemovesExactlyItsForces) {
  for (int kind = 0; kind < clothcmp::kSpringKindCount; ++kind) {
    clothcmp::SceneDef scene = grid_scene(8, 6);
    const clothcmp::Model all = clothcmp::build_model(scene);
    scene.cloth.enable_structural = kind != 0;
    scene.cloth.enable_shearing = kind != 1;
    scene.cloth.enable_bending = kind != 2;
    const clothcmp::Model without = clothcmp::build_model(scene);
    const std::vector<Vec3> x = perturbed(all, 0.03, 5 + kind);

    std::vector<Vec3> kind_force(x.size(), Vec3::Zero());
    for (const clothcmp::Spring& s : all.springs) {
      if (static_cast<int>(s.kind) != kind) continue;
      const Vec3 d = x[s.a] - x[s.b];
      const Vec3 f = all.kind_stiffness[kind] * (d.norm() - s.rest_length) * d.normalized();
      kind_force[s.a] -= f;
      kind_force[s.b] += f;
    }
    const std::vector<Vec3> plain_all = spring_forces(all, x);
    const std::vector<Vec3> plain_without = spring_forces(without, x);
    const std::vector<Vec3> stage_all = stage_forces(all, x);
    const std::vector<Vec3> stage_without = stage_forces(without, x);
    const std::vector<double> scale = force_scale(all, x);
    double removed = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      removed = std::max(removed, kind_force[i].norm());
      EXPECT_LE((plain_all[i] - plain_without[i] - kind_force[i]).norm(), 1e-12 * scale[i])
          << "kind " << kind << " vertex " << i;
      EXPECT_LE((stage_all[i] - stage_without[i] - kind_force[i]).norm(), 1e-12 * scale[i])
          << "kind " << kind << " vertex " << i;
    }
    EXPECT_GT(removed, 1.0) << "kind " << kind;  // the disabled kind did carry force
    // No force work for the disabled kind: two batches (grid directions) per enabled kind.
    EXPECT_EQ(mycloth::make_setup(without, mycloth::Options{}).force_batches.size(), 4u);
  }
}

}  // namespace
