// The drape criteria (docs/bullet-mapping.md) for the CS184 sphere and plane scenes under both
// Bullet paths: no vertex more than 1 mm inside the sphere or below the plane at any frame, the
// cloth resting on the collider at the end, no explosion.
//
// The suite runs the scenes at 25x25 (same cloth: 1 m, 150 kg/m^2, ks 5000, 3 s) to keep
// it fast; the full 50x50 scenes run as DISABLED_ tests:
//   bullet_drape_test --gtest_also_run_disabled_tests --gtest_filter='*FullSize*'
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "bullet_ref/bullet_ref.h"
#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"

namespace {

using bullet_ref::Path;
using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::Vec3;

struct Drape {
  bool failed = false;
  std::string failure;
  double max_penetration = 0.0;  // m, deepest vertex inside a collider over all frames
  double max_strain = 0.0;       // over all frames
  double final_kinetic = 0.0;    // J
  double released = 0.0;         // J, gravitational energy released by the end
  double final_gap = 0.0;        // m, smallest |distance to a collider surface| at the end
  double final_highest = 0.0;    // m, highest vertex's height above the plane (plane scenes)
};

double surface_gap(const Model& model, const Vec3& x) {
  double gap = INFINITY;
  for (const auto& s : model.spheres) {
    gap = std::min(gap, std::abs((x - s.origin).norm() - s.radius));
  }
  for (const auto& p : model.planes) gap = std::min(gap, std::abs(p.normal.dot(x - p.point)));
  return gap;
}

Drape drape(Path path, const std::string& file, int grid) {
  SceneDef scene = clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + file);
  scene.cloth.num_width_points = grid;
  scene.cloth.num_height_points = grid;
  const Model model = clothcmp::build_model(scene);
  auto solver = bullet_ref::make_solver(path, model, scene);
  const long per_frame = std::lround(model.frame_interval / solver->dt());

  Drape d;
  const double e0 = clothcmp::gravitational_energy(model, model.initial_positions);
  for (int frame = 1; frame <= model.frame_count; ++frame) {
    for (long i = 0; i < per_frame; ++i) solver->step();
    if (solver->failure().failed) {
      d.failed = true;
      d.failure = solver->failure().reason;
      return d;
    }
    const clothcmp::StateFigures f = clothcmp::state_figures(model, solver->positions());
    d.max_penetration = std::max(d.max_penetration, f.max_penetration);
    d.max_strain = std::max(d.max_strain, f.max_strain);
  }
  const auto x = solver->positions();
  std::vector<Vec3> v(model.vertex_count());
  solver->velocities(v);
  d.final_kinetic = clothcmp::kinetic_energy(model, v);
  d.released = e0 - clothcmp::gravitational_energy(model, x);
  d.final_gap = INFINITY;
  d.final_highest = -INFINITY;
  for (const Vec3& p : x) {
    d.final_gap = std::min(d.final_gap, surface_gap(model, p));
    for (const auto& plane : model.planes) {
      d.final_highest = std::max(d.final_highest, plane.normal.dot(p - plane.point));
    }
  }
  return d;
}

void expect_drapes(const Drape& d) {
  ASSERT_FALSE(d.failed) << d.failure;
  EXPECT_LE(d.max_penetration, 1e-3);
  // No explosion: Bullet has no 10 % cap, but the cloth stays a cloth.
  EXPECT_LT(d.max_strain, 0.5);
  // At rest: what is still moving is a millionth-scale part of what the fall released...
  EXPECT_GT(d.released, 0.0);
  EXPECT_LT(d.final_kinetic, 1e-5 * d.released);
  // ...and it lies on the collider, not a margin above it.
  EXPECT_LT(d.final_gap, 1e-3);
}

struct Case {
  Path path;
  const char* scene;
  const char* name;
};

class BulletDrape : public testing::TestWithParam<Case> {};

TEST_P(BulletDrape, SmallGrid) {
  const Drape d = drape(GetParam().path, GetParam().scene, 25);
  expect_drapes(d);
  if (std::string(GetParam().scene) == "drape_plane.json") {
    EXPECT_LT(d.final_highest, 1e-3);
  }
}

TEST_P(BulletDrape, DISABLED_FullSize) {
  const Drape d = drape(GetParam().path, GetParam().scene, 50);
  expect_drapes(d);
  if (std::string(GetParam().scene) == "drape_plane.json") {
    EXPECT_LT(d.final_highest, 1e-3);
  }
  std::printf("max penetration %.3g m, max strain %.3g, final KE %.3g J of %.4g J released\n",
              d.max_penetration, d.max_strain, d.final_kinetic, d.released);
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, BulletDrape,
    testing::Values(Case{Path::classic, "drape_sphere.json", "ClassicSphere"},
                    Case{Path::classic, "drape_plane.json", "ClassicPlane"},
                    Case{Path::deformable, "drape_sphere.json", "DeformableSphere"},
                    Case{Path::deformable, "drape_plane.json", "DeformablePlane"}),
    [](const testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

}  // namespace
