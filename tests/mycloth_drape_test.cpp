// Whole runs of the shipped scenes: the cloth comes to rest on the sphere, stays above
// the plane, and with self-collision folds on the plane without passing through itself
// (within the tolerance CS184's same-box-only test achieves, measured below).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;

clothcmp::SceneDef scene_file(const std::string& name) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + name);
}

struct SceneRun {
  clothcmp::Model model;
  mycloth::Setup setup;
  mycloth::State state;

  explicit SceneRun(const clothcmp::SceneDef& scene)
      : model(clothcmp::build_model(scene)),
        setup(mycloth::make_setup(model, mycloth::options_from(scene))),
        state(mycloth::make_state(model, setup.options)) {}

  void frame() {
    for (int s = 0; s < setup.options.steps_per_frame; ++s) mycloth::step(model, setup, state);
  }
  double kinetic() const {
    std::vector<Vec3> v(model.vertex_count());
    mycloth::velocities(setup, state, v);
    return clothcmp::kinetic_energy(model, v);
  }
};

TEST(DrapeSphere, RestsOnTopOfTheSphere) {
  const clothcmp::SceneDef scene = scene_file("drape_sphere.json");
  ASSERT_EQ(scene.spheres.size(), 1u);
  const clothcmp::SphereDef& sphere = scene.spheres[0];
  SceneRun run(scene);
  const double initial_potential = clothcmp::gravitational_energy(run.model, run.state.position);
  for (int f = 0; f < run.model.frame_count; ++f) run.frame();
  ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
  ASSERT_NEAR(run.state.time, 3.0, 1e-9);

  // No vertex more than 1 mm inside the sphere (CS184 pushes points out; the cap after
  // it can pull some back in a little: measured ~0.03 mm).
  double deepest = 0.0;
  for (const Vec3& x : run.state.position) {
    deepest = std::max(deepest, clothcmp::sphere_penetration(sphere, x));
  }
  EXPECT_LT(deepest, 1e-3);

  // The vertex whose initial (x, z) is nearest the cloth's centre sits on the sphere's
  // top, y = origin + radius = 0.4, within 1 cm.
  int centre = 0;
  const auto centre_distance = [&](int i) {
    const Vec3& x = run.model.initial_positions[i];
    return std::hypot(x.x() - 0.5 * scene.cloth.width, x.z() - 0.5 * scene.cloth.height);
  };
  for (int i = 1; i < run.model.vertex_count(); ++i) {
    if (centre_distance(i) < centre_distance(centre)) centre = i;
  }
  EXPECT_NEAR(run.state.position[centre].y(), sphere.origin.y() + sphere.radius, 0.01);

  // At rest: kinetic energy under 5e-2 J. The fall releases ~1300 J of the initial
  // ~1470 J potential (peak kinetic ~215 J at 0.5 s); measured at 3 s: ~1e-2 J (an rms
  // speed of ~1 cm/s, the cloth still creeping), against ~0.6 J at 1.5 s and ~0.14 J at
  // 2 s while it is still settling, so the bound fails a cloth that has not settled.
  const double kinetic = run.kinetic();
  RecordProperty("final_kinetic_J", clothcmp::format_double(kinetic));
  EXPECT_GT(initial_potential, 1000.0);
  EXPECT_LT(kinetic, 5e-2);
}

TEST(DrapePlane, NoVertexEverBelowThePlane) {
  const clothcmp::SceneDef scene = scene_file("drape_plane.json");
  ASSERT_EQ(scene.planes.size(), 1u);
  const clothcmp::PlaneDef& plane = scene.planes[0];
  SceneRun run(scene);
  double lowest = 1.0;
  for (int f = 0; f < run.model.frame_count; ++f) {
    for (int s = 0; s < run.setup.options.steps_per_frame; ++s) {
      mycloth::step(run.model, run.setup, run.state);
      for (const Vec3& x : run.state.position)
        lowest = std::min(lowest, plane.normal.dot(x - plane.point));
    }
  }
  ASSERT_FALSE(run.state.failure.failed) << run.state.failure.reason;
  // Checked after every step, not only at frames; and the cloth did reach the plane.
  EXPECT_GE(lowest, 0.0);
  double highest = 0.0;
  for (const Vec3& x : run.state.position) highest = std::max(highest, x.y());
  EXPECT_LT(highest, 0.01);
}

// Pairs of vertices closer than 2 thickness that are not grid neighbours within two
// rings (|dx| <= 2 and |dy| <= 2 are held apart by springs, not by self-collision).
struct ClosePairs {
  std::int64_t close = 0;  // closer than 2 thickness
  std::int64_t below = 0;  // closer than thickness
  double nearest = 1e300;  // m
};

// Uses a grid of 2-thickness cells, so only the 27 cells around each vertex are searched.
ClosePairs close_pairs(const clothcmp::Model& model, const std::vector<Vec3>& x) {
  const double reach = 2.0 * model.thickness;
  const int n = model.vertex_count();
  using Cell = std::array<std::int64_t, 3>;
  const auto cell_of = [&](const Vec3& p) {
    return Cell{static_cast<std::int64_t>(std::floor(p.x() / reach)),
                static_cast<std::int64_t>(std::floor(p.y() / reach)),
                static_cast<std::int64_t>(std::floor(p.z() / reach))};
  };
  std::vector<std::pair<Cell, int>> sorted(n);
  for (int i = 0; i < n; ++i) sorted[i] = {cell_of(x[i]), i};
  std::sort(sorted.begin(), sorted.end());

  ClosePairs result;
  for (int i = 0; i < n; ++i) {
    const Cell c = cell_of(x[i]);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const Cell key{c[0] + dx, c[1] + dy, c[2] + dz};
          auto it = std::lower_bound(sorted.begin(), sorted.end(), std::pair{key, -1});
          for (; it != sorted.end() && it->first == key; ++it) {
            const int j = it->second;
            if (j <= i) continue;
            if (std::abs(i % model.nw - j % model.nw) <= 2 &&
                std::abs(i / model.nw - j / model.nw) <= 2) {
              continue;
            }
            const double d = (x[i] - x[j]).norm();
            if (d >= reach) continue;
            ++result.close;
            if (d < model.thickness) ++result.below;
            result.nearest = std::min(result.nearest, d);
          }
        }
      }
    }
  }
  return result;
}

struct SelfCollisionRun {
  std::int64_t close = 0, below = 0;  // summed over every frame
  std::int64_t worst_frame_below = 0;
  double nearest = 1e300;
  ClosePairs final_pairs;
  double final_height = 0.0;  // m, max y at the end
  double final_depth = 0.0;   // m, extent along z at the end
};

SelfCollisionRun run_self_collision_scene(bool self_collision, double duration) {
  clothcmp::SceneDef scene = scene_file("cs184/selfCollision.json");
  scene.mycloth.self_collision = self_collision;
  scene.simulation.duration = duration;
  SceneRun run(scene);
  SelfCollisionRun result;
  ClosePairs pairs;
  for (int f = 0; f < run.model.frame_count; ++f) {
    run.frame();
    pairs = close_pairs(run.model, run.state.position);
    result.close += pairs.close;
    result.below += pairs.below;
    result.worst_frame_below = std::max(result.worst_frame_below, pairs.below);
    result.nearest = std::min(result.nearest, pairs.nearest);
  }
  EXPECT_FALSE(run.state.failure.failed) << run.state.failure.reason;
  result.final_pairs = pairs;
  double lo = 1e300, hi = -1e300;
  for (const Vec3& x : run.state.position) {
    result.final_height = std::max(result.final_height, x.y());
    lo = std::min(lo, x.z());
    hi = std::max(hi, x.z());
  }
  result.final_depth = hi - lo;
  return result;
}

// CS184's self-collision tests a point only against the points of its own hash box, so
// pairs straddling a box boundary are not pushed apart and some end closer than 2
// thickness. Measured on this scene (3 s, 270 frames, non-neighbour pairs):
//   with self-collision:    of pairs closer than 2 thickness, 0.97 % closer than the
//                           thickness (summed over frames); at most 28 such pairs in a
//                           frame; nearest ever 2.3 mm (0.24 thickness); at 3 s none
//                           (nearest 11.1 mm);
//   without self-collision: 20.8 %, up to 2727 in a frame, nearest 0.04 mm (over the
//                           first second alone, already well past every bound).
// Tolerance: fewer than 3 % of close pairs below the thickness over the run, at most 100
// in any frame, never closer than 0.1 thickness, under 1 % at the end; the first second
// without self-collision must fail the first three (so the check can tell).
TEST(SelfCollision, FoldsOnThePlaneWithoutPassingThroughItself) {
  const SelfCollisionRun on = run_self_collision_scene(true, 3.0);
  const double thickness = scene_file("cs184/selfCollision.json").cloth.thickness;
  RecordProperty("fraction_below_thickness", clothcmp::format_double(double(on.below) / on.close));
  RecordProperty("nearest_m", clothcmp::format_double(on.nearest));
  // The 1 m tall cloth collapses into a folded pile: low, and shorter along z than the
  // 1 m it would cover had it fallen flat.
  EXPECT_LT(on.final_height, 0.25);
  EXPECT_LT(on.final_depth, 0.8);
  ASSERT_GT(on.close, 0);
  EXPECT_LT(static_cast<double>(on.below) / on.close, 0.03);
  EXPECT_LE(on.worst_frame_below, 100);
  EXPECT_GT(on.nearest, 0.1 * thickness);
  if (on.final_pairs.close > 0) {
    EXPECT_LT(static_cast<double>(on.final_pairs.below) / on.final_pairs.close, 0.01);
  }

  // Without self-collision the layers interpenetrate within the first second.
  const SelfCollisionRun off = run_self_collision_scene(false, 1.0);
  EXPECT_GT(static_cast<double>(off.below) / off.close, 0.03);
  EXPECT_GT(off.worst_frame_below, 100);
  EXPECT_LT(off.nearest, 0.1 * thickness);
}

}  // namespace
