// Small systems with known answers, for both Bullet paths: a hanging spring's static
// stretch (classic through the kLST mapping), free fall, damped free fall against
// CS184's Verlet recurrence, and pins.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "bullet_ref/bullet_ref.h"
#include "core/model.h"
#include "core/scene.h"

namespace {

using bullet_ref::Path;
using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::Vec3;

constexpr double kG = 9.8;
const Path kPaths[] = {Path::classic, Path::deformable};

// A Model of free points (no springs). Bullet's step and damping come from the scene
// (scene_with_damping below): CS184's step, 1/2700 s, unless told.
Model points(const std::vector<Vec3>& x, double mass) {
  Model m;
  m.nw = static_cast<int>(x.size());
  m.nh = 1;
  m.initial_positions = x;
  m.mass.assign(x.size(), mass);
  m.inverse_mass.assign(x.size(), 1.0 / mass);
  m.pinned.assign(x.size(), 0);
  m.kind_enabled = {true, true, true};
  m.kind_stiffness = {0.0, 0.0, 0.0};
  m.gravity = Vec3(0.0, -kG, 0.0);
  m.frame_interval = 1.0 / 90.0;
  return m;
}

// The default scene (90 frames per second, 30 steps per frame) with CS184's percent
// damping per step.
SceneDef scene_with_damping(double damping_percent) {
  SceneDef scene;
  scene.cloth.damping = damping_percent;
  return scene;
}

// Vertex 0 pinned at the origin, vertex 1 hanging `rest` below it on a spring of ks.
Model hanging_spring(double mass, double ks, double rest) {
  Model m = points({Vec3(0.0, 0.0, 0.0), Vec3(0.0, -rest, 0.0)}, mass);
  m.pinned[0] = 1;
  m.inverse_mass[0] = 0.0;
  m.pinned_indices = {0};
  m.springs.push_back({1, 0, rest, clothcmp::SpringKind::structural});
  m.kind_stiffness = {ks, ks, 0.2 * ks};
  return m;
}

void run(clothcmp::Solver& solver, double seconds) {
  const long steps = std::lround(seconds / solver.dt());
  for (long i = 0; i < steps; ++i) solver.step();
  ASSERT_FALSE(solver.failure().failed) << solver.failure().reason;
}

class BulletPhysics : public testing::TestWithParam<Path> {
 protected:
  // The tolerances below are for Bullet's double build (the default); the float build's
  // rounding (1e-7 relative, and kLST ~ 1e-5) is far coarser.
  void SetUp() override {
    if (!bullet_ref::uses_double_precision()) GTEST_SKIP() << "needs bullet-float64";
  }
  std::string path_name() const { return bullet_ref::path_name(GetParam()); }
};

// Static stretch m g / ks: within 0.1 % for the deformable path's N/m spring; within 1 %
// for the classic path through the kLST formula (its PBD projection is first-order in
// the strain: measured -0.24 % at this 0.5 % strain), at several iteration counts and
// Bullet time steps. The formula is exact for one link, so the classic path runs it
// alone here (klst_calibration "formula"); the fitted factor is for meshes.
TEST_P(BulletPhysics, HangingSpringStretchesByMgOverKs) {
  const double mass = 0.05, ks = 1000.0, rest = 0.1;
  const Model model = hanging_spring(mass, ks, rest);
  const double expected = mass * kG / ks;
  struct Case {
    int iterations;
    int substeps;  // 0: the scene's dt
  };
  for (const Case c : {Case{4, 0}, Case{1, 0}, Case{10, 0}, Case{4, 10}}) {
    SceneDef scene = scene_with_damping(0.2);
    scene.bullet.position_iterations = c.iterations;
    scene.bullet.klst_calibration = clothcmp::KlstCalibration::formula;
    if (c.substeps > 0) scene.bullet.substeps_per_frame = c.substeps;
    auto solver = bullet_ref::make_solver(GetParam(), model, scene);
    run(*solver, 4.0);
    const double stretch = -solver->positions()[1].y() - rest;
    const double tolerance = GetParam() == Path::classic ? 0.01 : 0.001;
    EXPECT_NEAR(stretch, expected, tolerance * expected)
        << path_name() << " iterations " << c.iterations << " substeps " << c.substeps;
    EXPECT_EQ(solver->positions()[0], Vec3::Zero());
  }
}

// Undamped free fall from rest: symplectic Euler gives y = -g t^2 / 2 - g h t / 2, so the
// stated tolerance against the parabola is g h t (first order in the step h).
TEST_P(BulletPhysics, FreeFallFollowsTheParabola) {
  const Model model = points({Vec3(0.3, 2.0, -0.1), Vec3(1.0, 5.0, 2.0)}, 0.06);
  const SceneDef scene = scene_with_damping(0.0);
  auto solver = bullet_ref::make_solver(GetParam(), model, scene);
  const double t = 1.0;
  run(*solver, t);
  ASSERT_NEAR(solver->time(), t, 1e-12);
  const double h = solver->dt();
  std::vector<Vec3> v(2);
  solver->velocities(v);
  for (int i = 0; i < 2; ++i) {
    const Vec3 x0 = model.initial_positions[i];
    const Vec3 x = solver->positions()[i];
    EXPECT_NEAR(x.x(), x0.x(), 1e-12) << path_name();
    EXPECT_NEAR(x.z(), x0.z(), 1e-12) << path_name();
    EXPECT_NEAR(x.y(), x0.y() - 0.5 * kG * t * t, kG * h * t) << path_name();
    EXPECT_NEAR(v[i].y(), -kG * t, 1e-6) << path_name();
  }
}

// CS184's damped Verlet, x' = x + (1 - d)(x - x_prev) + g h^2, from rest. The classic
// path is the same recurrence (kDP = d; Bullet steps with a float-rounded dt, hence
// 1e-7 m); the deformable path damps gravity's increment too (drag after forces), a
// relative difference of d, so 0.5 % of the fall.
TEST_P(BulletPhysics, DampedFallMatchesCs184Verlet) {
  const Model model = points({Vec3(0.0, 1.0, 0.0)}, 0.06);
  const SceneDef scene = scene_with_damping(0.2);
  auto solver = bullet_ref::make_solver(GetParam(), model, scene);
  const double d = scene.cloth.damping / 100.0, h = scene.step_dt();
  ASSERT_EQ(solver->dt(), h);
  double y = 1.0, y_prev = 1.0;
  const int steps = 2700;
  for (int i = 0; i < steps; ++i) {
    const double next = y + (1.0 - d) * (y - y_prev) - kG * h * h;
    y_prev = y;
    y = next;
    solver->step();
  }
  const double fall = 1.0 - y;
  const double tolerance = GetParam() == Path::classic ? 1e-7 : 0.005 * fall;
  EXPECT_NEAR(solver->positions()[0].y(), y, tolerance) << path_name();
}

// Pinned vertices of a real cloth never move, whatever the springs pull.
TEST_P(BulletPhysics, PinnedVerticesStayPut) {
  const SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/pinned2.json");
  const Model model = clothcmp::build_model(scene);
  auto solver = bullet_ref::make_solver(GetParam(), model, scene);
  run(*solver, 0.1);
  std::vector<Vec3> v(model.vertex_count());
  solver->velocities(v);
  ASSERT_FALSE(model.pinned_indices.empty());
  for (int i : model.pinned_indices) {
    EXPECT_EQ(solver->positions()[i], model.initial_positions[i]) << path_name() << " " << i;
    EXPECT_EQ(v[i], Vec3::Zero()) << path_name() << " " << i;
  }
  // ...while the rest of the cloth has fallen.
  EXPECT_LT(solver->positions()[model.index(model.nw / 2, model.nh - 1)].y(), 0.99);
}

TEST_P(BulletPhysics, NameAndSettings) {
  const Model model = points({Vec3::Zero()}, 1.0);
  const SceneDef scene = scene_with_damping(0.2);
  auto solver = bullet_ref::make_solver(GetParam(), model, scene);
  EXPECT_EQ(solver->name(), path_name());
  const nlohmann::json s = solver->settings();
  EXPECT_EQ(s.at("dt").get<double>(), solver->dt());
  EXPECT_EQ(s.at("margin").get<double>(), scene.bullet.margin);
  EXPECT_EQ(s.at("sdf_voxel").get<double>(), scene.bullet.sdf_voxel);
}

// A Bullet step that does not divide the frame interval is refused, not rounded.
TEST_P(BulletPhysics, RejectsAStepNotDividingTheFrame) {
  const Model model = points({Vec3::Zero()}, 1.0);
  SceneDef scene = scene_with_damping(0.2);
  scene.bullet.dt = 1.0 / 1000.0;
  EXPECT_THROW(bullet_ref::make_solver(GetParam(), model, scene), clothcmp::SceneError);
}

INSTANTIATE_TEST_SUITE_P(BothPaths, BulletPhysics, testing::ValuesIn(kPaths),
                         [](const testing::TestParamInfo<Path>& info) {
                           return std::string(info.param == Path::classic ? "classic"
                                                                          : "deformable");
                         });

}  // namespace
