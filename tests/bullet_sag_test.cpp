// How well the kLST mapping holds in a full mesh: the CS184 pinned2 cloth (pinned at two
// corners) hangs for 3 s under mycloth and under each Bullet path; the static shapes are
// compared. mycloth runs without its 10 % deformation cap and self-collision, so both
// sides are the same springs and nothing else. docs/bullet-mapping.md quotes the
// full-size figures, printed by
//   bullet_sag_test --gtest_also_run_disabled_tests --gtest_filter='*FullSize*'
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "bullet_ref/bullet_ref.h"
#include "core/energy.h"
#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using bullet_ref::Path;
using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::Vec3;

struct Sag {
  double sag = 0.0;      // m, pin height minus the lowest vertex
  double rms = 0.0;      // m, RMS vertex distance to mycloth's shape
  double max = 0.0;      // m, max vertex distance to mycloth's shape
  double elastic = 0.0;  // J, our elastic energy of the shape
};

struct Comparison {
  Sag mycloth, classic, deformable;
};

SceneDef pinned2(int grid, double ks) {
  SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/pinned2.json");
  scene.cloth.num_width_points = grid;
  scene.cloth.num_height_points = grid;
  scene.cloth.ks = ks;
  scene.cloth.pinned = {{0, 0}, {grid - 1, 0}};
  scene.mycloth.deformation_cap = false;
  scene.mycloth.self_collision = false;
  return scene;
}

void settle(clothcmp::Solver& solver, double seconds) {
  const long steps = std::lround(seconds / solver.dt());
  for (long i = 0; i < steps; ++i) solver.step();
  ASSERT_FALSE(solver.failure().failed) << solver.name() << ": " << solver.failure().reason;
}

Sag measure(const Model& model, std::span<const Vec3> x, std::span<const Vec3> reference) {
  Sag s;
  double lowest = INFINITY, sum = 0.0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    lowest = std::min(lowest, x[i].y());
    const double d = (x[i] - reference[i]).norm();
    sum += d * d;
    s.max = std::max(s.max, d);
  }
  s.sag = model.initial_positions[model.pinned_indices[0]].y() - lowest;
  s.rms = std::sqrt(sum / model.vertex_count());
  s.elastic = clothcmp::elastic_energy(model, x);
  return s;
}

Comparison compare(int grid, double ks) {
  const SceneDef scene = pinned2(grid, ks);
  const Model model = clothcmp::build_model(scene);
  const double seconds = 3.0;
  auto mine = mycloth::make_solver(model, mycloth::options_from(scene));
  auto classic = bullet_ref::make_solver(Path::classic, model, scene);
  auto deformable = bullet_ref::make_solver(Path::deformable, model, scene);
  Comparison c;
  settle(*mine, seconds);
  settle(*classic, seconds);
  settle(*deformable, seconds);
  const auto reference = mine->positions();
  c.mycloth = measure(model, reference, reference);
  c.classic = measure(model, classic->positions(), reference);
  c.deformable = measure(model, deformable->positions(), reference);
  return c;
}

void print(const char* what, const Comparison& c) {
  const auto line = [&](const char* name, const Sag& s) {
    std::printf("%s %-18s sag %.4f m (%+.2f %%)  rms %.4f m  max %.4f m  elastic %.2f J\n", what,
                name, s.sag, 100.0 * (s.sag / c.mycloth.sag - 1.0), s.rms, s.max, s.elastic);
  };
  line("mycloth", c.mycloth);
  line("bullet-classic", c.classic);
  line("bullet-deformable", c.deformable);
}

// 20x20 keeps the suite fast; the tolerances are the full-size figures with room.
TEST(BulletSag, ClassicMappingHoldsInAMesh) {
  const Comparison c = compare(20, 5000.0);
  print("20x20 ks 5000", c);
  EXPECT_NEAR(c.classic.sag, c.mycloth.sag, 0.03 * c.mycloth.sag);
  EXPECT_LT(c.classic.rms, 0.03);
  // The N/m spring force is the same physics as mycloth's: only the integrators differ.
  EXPECT_LT(c.deformable.rms, 1e-3);
}

TEST(BulletSag, DISABLED_FullSize) {
  for (double ks : {500.0, 5000.0, 50000.0}) {
    const Comparison c = compare(50, ks);
    print(("50x50 ks " + std::to_string(static_cast<int>(ks))).c_str(), c);
  }
}

}  // namespace
