// Collision stage (mycloth/collide.cpp), rule by rule as docs/mycloth.md ("Collisions") and
// docs/integrators.md (friction laws) state them:
// - sphere: a point inside moves towards the surface point in the direction of x from
//   the centre, x = x_prev + keep (target - x_prev), keep = 1 - friction per step;
// - plane: only when x and x_prev lie on opposite sides; the target is x projected on the
//   plane, moved SURFACE_OFFSET = 1e-4 m back to the side the point came from; with
//   resting plane contacts also when x ends within SURFACE_OFFSET on that side;
// - pinned points are untouched; spheres in order, then planes in order;
// - per_second friction: keep = (1 - f)^(dt / dt_scene), so the fraction of tangential
//   motion lost per second of sliding contact does not depend on the step.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::PlaneDef;
using clothcmp::SphereDef;
using clothcmp::StepLaw;
using clothcmp::Vec3;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kSurfaceOffset = 1e-4;  // m, CS184's SURFACE_OFFSET

// Free points of 1 kg in a row, no springs, at the default step (1/2700 s).
clothcmp::Model points(const std::vector<Vec3>& x) {
  clothcmp::Model m;
  m.nw = static_cast<int>(x.size());
  m.nh = 1;
  m.initial_positions = x;
  m.mass.assign(x.size(), 1.0);
  m.inverse_mass.assign(x.size(), 1.0);
  m.pinned.assign(x.size(), 0);
  m.kind_enabled = {false, false, false};
  return m;
}

mycloth::Options plain_options() {
  mycloth::Options options;
  options.deformation_cap = false;
  options.self_collision = false;
  return options;
}

// One collision stage on `model` with the points at x, coming from x_prev.
std::vector<Vec3> collide_once(const clothcmp::Model& model, const std::vector<Vec3>& previous,
                               const std::vector<Vec3>& x,
                               const mycloth::Options& options = plain_options()) {
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  state.previous_position = previous;
  state.position = x;
  mycloth::collide(model, setup, state);
  EXPECT_EQ(state.previous_position, previous);  // the stage moves x only
  return state.position;
}

// The rules written out from docs/mycloth.md, for the expected values.
Vec3 sphere_rule(const SphereDef& s, double keep, const Vec3& previous, const Vec3& x) {
  if ((x - s.origin).norm() >= s.radius) return x;
  const Vec3 target = s.origin + s.radius * (x - s.origin).normalized();
  return previous + keep * (target - previous);
}

Vec3 plane_rule(const PlaneDef& p, double keep, const Vec3& previous, const Vec3& x) {
  const double now = p.normal.dot(x - p.point);
  const double before = p.normal.dot(previous - p.point);
  if ((now < 0.0) == (before < 0.0)) return x;
  const double side = before < 0.0 ? -1.0 : 1.0;
  const Vec3 target = x - (now - side * kSurfaceOffset) * p.normal;
  return previous + keep * (target - previous);
}

void expect_near(const Vec3& actual, const Vec3& expected, double tolerance) {
  EXPECT_LE((actual - expected).norm(), tolerance)
      << "actual " << actual.transpose() << ", expected " << expected.transpose();
}

// Tolerances of 1e-15 m: the points are within 2 m of the origin, where one rounding is
// 2.2e-16 m, and each rule is a handful of roundings.
constexpr double kRounding = 1e-15;

TEST(SphereRule, FrictionlessTargetIsTheSurfacePointInTheDirectionOfX) {
  clothcmp::Model model = points({Vec3(1.1, 2.2, 2.85)});
  model.spheres = {{Vec3(1.0, 2.0, 3.0), 0.5, 0.0}};
  const Vec3 previous(1.2, 2.6, 2.9);  // outside, above
  const Vec3 x(1.1, 2.2, 2.85);        // inside: 0.27 from the centre
  const Vec3 result = collide_once(model, {previous}, {x})[0];
  const Vec3 offset = result - model.spheres[0].origin;
  EXPECT_NEAR(offset.norm(), 0.5, kRounding);
  // Along x's direction from the centre, not along the motion or to the nearest point
  // of the path.
  const Vec3 direction = (x - model.spheres[0].origin).normalized();
  EXPECT_LE(offset.normalized().cross(direction).norm(), 4 * kEps);
  EXPECT_GT(offset.normalized().dot(direction), 0.0);
}

TEST(SphereRule, FrictionScalesTheMoveFromXPrev) {
  for (const double friction : {0.3, 0.75}) {
    clothcmp::Model model = points({Vec3::Zero()});
    model.spheres = {{Vec3(1.0, 2.0, 3.0), 0.5, friction}};
    const Vec3 previous(1.2, 2.6, 2.9), x(1.1, 2.2, 2.85);
    const Vec3 target = Vec3(1.0, 2.0, 3.0) + 0.5 * (x - Vec3(1.0, 2.0, 3.0)).normalized();
    const Vec3 result = collide_once(model, {previous}, {x})[0];
    expect_near(result, previous + (1.0 - friction) * (target - previous), kRounding);
    // So it ends on the segment from x_prev to the target, short of the target.
    EXPECT_NEAR((result - previous).norm() + (target - result).norm(), (target - previous).norm(),
                kRounding);
    EXPECT_GT((target - result).norm(), 0.01);
  }
  // Friction 1: the point goes back to x_prev exactly.
  clothcmp::Model model = points({Vec3::Zero()});
  model.spheres = {{Vec3(1.0, 2.0, 3.0), 0.5, 1.0}};
  const Vec3 previous(1.2, 2.6, 2.9);
  EXPECT_EQ(collide_once(model, {previous}, {Vec3(1.1, 2.2, 2.85)})[0], previous);
}

TEST(SphereRule, NoEffectOutsideOrOnTheSurface) {
  clothcmp::Model model = points({Vec3::Zero(), Vec3::Zero(), Vec3::Zero()});
  model.spheres = {{Vec3::Zero(), 0.5, 0.3}};
  // Outside; exactly on the surface (|x - o|^2 = r^2 = 0.25); outside though x_prev was
  // inside (only x is tested).
  const std::vector<Vec3> x = {Vec3(0.3, 0.3, 0.3), Vec3(0.5, 0.0, 0.0), Vec3(0.0, 0.0, 0.6)};
  const std::vector<Vec3> previous = {Vec3(0.3, 0.4, 0.3), Vec3(0.6, 0.0, 0.0),
                                      Vec3(0.0, 0.0, 0.1)};
  EXPECT_EQ(collide_once(model, previous, x), x);
}

TEST(PlaneRule, OnlyWhenXAndXPrevAreOnOppositeSides) {
  clothcmp::Model model = points({Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()});
  model.planes = {{Vec3(0.0, 0.5, 0.0), Vec3::UnitY(), 0.0}};
  // Both above; both below (a point already through stays there); above to exactly on
  // the plane (distance 0 counts as the positive side); on the plane to above.
  const std::vector<Vec3> previous = {Vec3(0.1, 0.7, 0.2), Vec3(0.1, 0.3, 0.2), Vec3(0.1, 0.7, 0.2),
                                      Vec3(0.1, 0.5, 0.2)};
  const std::vector<Vec3> x = {Vec3(0.1, 0.6, 0.2), Vec3(0.1, 0.2, 0.2), Vec3(0.1, 0.5, 0.2),
                               Vec3(0.1, 0.6, 0.2)};
  EXPECT_EQ(collide_once(model, previous, x), x);
}

TEST(PlaneRule, TargetIsTheSurfaceOffsetBackOnTheSideItCameFrom) {
  clothcmp::Model model = points({Vec3::Zero(), Vec3::Zero(), Vec3::Zero()});
  model.planes = {{Vec3(0.0, 0.5, 0.0), Vec3::UnitY(), 0.0}};
  // From above through; from below through; from exactly on the plane (the positive
  // side) to below.
  const std::vector<Vec3> previous = {Vec3(0.1, 0.6, 0.2), Vec3(0.3, 0.4, -0.1),
                                      Vec3(0.0, 0.5, 0.0)};
  const std::vector<Vec3> x = {Vec3(0.15, 0.4, 0.25), Vec3(0.35, 0.55, -0.2),
                               Vec3(0.05, 0.45, 0.0)};
  const std::vector<Vec3> result = collide_once(model, previous, x);
  expect_near(result[0], Vec3(0.15, 0.5 + kSurfaceOffset, 0.25), kRounding);
  expect_near(result[1], Vec3(0.35, 0.5 - kSurfaceOffset, -0.2), kRounding);
  expect_near(result[2], Vec3(0.05, 0.5 + kSurfaceOffset, 0.0), kRounding);

  // A tilted plane: the point ends 1e-4 m from it on the side it came from, moved along
  // the normal only.
  clothcmp::Model tilted = points({Vec3::Zero()});
  const Vec3 normal = Vec3(1.0, 2.0, -0.5).normalized();
  tilted.planes = {{Vec3(0.2, 0.1, 0.3), normal, 0.0}};
  const Vec3 before(0.5, 0.8, 0.1), after(0.1, -0.2, 0.4);
  ASSERT_GT(normal.dot(before - tilted.planes[0].point), 0.0);
  ASSERT_LT(normal.dot(after - tilted.planes[0].point), 0.0);
  const Vec3 moved = collide_once(tilted, {before}, {after})[0];
  EXPECT_NEAR(normal.dot(moved - tilted.planes[0].point), kSurfaceOffset, kRounding);
  EXPECT_LE((moved - after).cross(normal).norm(), kRounding);
}

TEST(PlaneRule, FrictionScalesTheMoveFromXPrev) {
  clothcmp::Model model = points({Vec3::Zero()});
  model.planes = {{Vec3(0.0, 0.5, 0.0), Vec3::UnitY(), 0.5}};
  const Vec3 previous(0.1, 0.6, 0.2), x(0.3, 0.4, 0.25);
  const Vec3 target(0.3, 0.5 + kSurfaceOffset, 0.25);
  const Vec3 result = collide_once(model, {previous}, {x})[0];
  expect_near(result, previous + 0.5 * (target - previous), kRounding);
  // Tangential motion halved, and the point stays on its side.
  EXPECT_NEAR(result.x() - previous.x(), 0.5 * (x.x() - previous.x()), kRounding);
  EXPECT_GT(result.y(), 0.5);
}

mycloth::Options resting_options() {
  mycloth::Options options = plain_options();
  options.plane_contact = mycloth::PlaneContact::resting;
  return options;
}

// Resting contacts: a point that ends within the surface offset of the plane, on the side
// it came from, has the same target as a crossing; one beyond the offset is left alone.
TEST(PlaneRule, RestingAlsoActsWithinTheSurfaceOffsetOnTheSideItCameFrom) {
  clothcmp::Model model = points(std::vector<Vec3>(5, Vec3::Zero()));
  model.planes = {{Vec3(0.0, 0.5, 0.0), Vec3::UnitY(), 0.0}};
  // Above and within the offset (from above, and from exactly on the plane); below and
  // within it, from below; just beyond the offset above; through from above.
  const std::vector<Vec3> previous = {Vec3(0.1, 0.6, 0.2), Vec3(0.2, 0.5, 0.0), Vec3(0.3, 0.4, 0.1),
                                      Vec3(0.1, 0.6, 0.0), Vec3(0.1, 0.6, 0.2)};
  const std::vector<Vec3> x = {Vec3(0.15, 0.5 + 0.5 * kSurfaceOffset, 0.25), Vec3(0.25, 0.5, 0.0),
                               Vec3(0.35, 0.5 - 0.5 * kSurfaceOffset, 0.1),
                               Vec3(0.1, 0.5 + 1.5 * kSurfaceOffset, 0.0), Vec3(0.15, 0.4, 0.25)};
  const std::vector<Vec3> result = collide_once(model, previous, x, resting_options());
  expect_near(result[0], Vec3(0.15, 0.5 + kSurfaceOffset, 0.25), kRounding);
  expect_near(result[1], Vec3(0.25, 0.5 + kSurfaceOffset, 0.0), kRounding);
  expect_near(result[2], Vec3(0.35, 0.5 - kSurfaceOffset, 0.1), kRounding);
  EXPECT_EQ(result[3], x[3]);
  EXPECT_EQ(result[4], collide_once(model, previous, x)[4]);  // a crossing: CS184's
  // CS184's crossing rule leaves the points within the offset where they are.
  const std::vector<Vec3> crossing = collide_once(model, previous, x);
  for (const int i : {0, 1, 2, 3}) EXPECT_EQ(crossing[i], x[i]) << i;

  // Friction scales the move from x_prev as on a crossing.
  clothcmp::Model rough = points({Vec3::Zero()});
  rough.planes = {{Vec3(0.0, 0.5, 0.0), Vec3::UnitY(), 0.5}};
  const Vec3 before(0.1, 0.5 + kSurfaceOffset, 0.2), after(0.3, 0.5 + 0.2 * kSurfaceOffset, 0.2);
  const Vec3 held = collide_once(rough, {before}, {after}, resting_options())[0];
  expect_near(held, before + 0.5 * (Vec3(0.3, 0.5 + kSurfaceOffset, 0.2) - before), kRounding);
}

TEST(Colliders, PinnedPointsAreUntouched) {
  clothcmp::Model model = points({Vec3::Zero(), Vec3::Zero()});
  model.pinned = {1, 0};
  model.inverse_mass[0] = 0.0;
  model.pinned_indices = {0};
  model.spheres = {{Vec3::Zero(), 0.5, 0.0}};
  model.planes = {{Vec3(0.0, 0.05, 0.0), Vec3::UnitY(), 0.0}};
  // Both points inside the sphere and through the plane; only the free one moves.
  const std::vector<Vec3> previous = {Vec3(0.1, 0.1, 0.0), Vec3(0.1, 0.1, 0.0)};
  const std::vector<Vec3> x = {Vec3(0.1, 0.0, 0.0), Vec3(0.1, 0.0, 0.0)};
  const std::vector<Vec3> result = collide_once(model, previous, x);
  EXPECT_EQ(result[0], x[0]);
  EXPECT_NE(result[1], x[1]);
}

// Each point meets the spheres in list order, then the planes in list order, each seeing
// where the one before left it. Here the point starts inside two overlapping spheres;
// the first pushes it (part way, friction 0.2) into the second's reach, the second pushes
// it out through the plane y = 0.25, and that plane's push carries it through z = 0.15.
// Measured: leaving out any one collider moves the result by 32 to 79 mm, reversing the
// spheres by 44 mm, reversing the planes by 15 mm, planes before spheres by 67 mm.
TEST(Colliders, SpheresInOrderThenPlanes) {
  clothcmp::Model model = points({Vec3::Zero()});
  model.spheres = {{Vec3(0.0, 0.0, 0.0), 0.5, 0.2}, {Vec3(0.6, 0.0, 0.0), 0.4, 0.1}};
  model.planes = {{Vec3(0.0, 0.25, 0.0), Vec3::UnitY(), 0.3},
                  {Vec3(0.0, 0.0, 0.15), -Vec3::UnitZ(), 0.0}};
  const Vec3 previous(0.3, 0.3, 0.1), x(0.3, 0.05, 0.1);
  const auto in_order = [&](const std::vector<SphereDef>& spheres,
                            const std::vector<PlaneDef>& planes) {
    Vec3 y = x;
    for (const SphereDef& s : spheres) y = sphere_rule(s, 1.0 - s.friction, previous, y);
    for (const PlaneDef& p : planes) y = plane_rule(p, 1.0 - p.friction, previous, y);
    return y;
  };
  const Vec3 result = collide_once(model, {previous}, {x})[0];
  expect_near(result, in_order(model.spheres, model.planes), kRounding);

  // Every collider acted: leaving out any one changes the result.
  for (std::size_t k = 0; k < 4; ++k) {
    clothcmp::Model fewer = model;
    if (k < 2) {
      fewer.spheres.erase(fewer.spheres.begin() + static_cast<std::ptrdiff_t>(k));
    } else {
      fewer.planes.erase(fewer.planes.begin() + static_cast<std::ptrdiff_t>(k - 2));
    }
    const Vec3 without = collide_once(fewer, {previous}, {x})[0];
    expect_near(without, in_order(fewer.spheres, fewer.planes), kRounding);
    EXPECT_GT((without - result).norm(), 0.01) << "collider " << k;
  }
  // The order matters here, so the stage's order is the one tested.
  clothcmp::Model reversed = model;
  std::swap(reversed.spheres[0], reversed.spheres[1]);
  std::swap(reversed.planes[0], reversed.planes[1]);
  EXPECT_GT((collide_once(reversed, {previous}, {x})[0] - result).norm(), 0.01);
  Vec3 planes_first = x;
  for (const PlaneDef& p : model.planes) {
    planes_first = plane_rule(p, 1.0 - p.friction, previous, planes_first);
  }
  for (const SphereDef& s : model.spheres) {
    planes_first = sphere_rule(s, 1.0 - s.friction, previous, planes_first);
  }
  EXPECT_GT((planes_first - result).norm(), 0.01);
}

// ---- The per-second friction law ----

clothcmp::SceneDef friction_scene(StepLaw law) {
  clothcmp::SceneDef scene;
  scene.cloth.num_width_points = 4;
  scene.cloth.num_height_points = 4;
  scene.spheres = {{Vec3(0.5, 0.2, 0.5), 0.2, 0.3}, {Vec3(0.0, -5.0, 0.0), 1.0, 1.0}};
  scene.planes = {{Vec3::Zero(), Vec3::UnitY(), 0.5}, {Vec3(0.0, -1.0, 0.0), Vec3::UnitY(), 0.0}};
  scene.mycloth.friction_model = law;
  return scene;
}

mycloth::Setup setup_at(const clothcmp::SceneDef& scene, int steps_per_frame) {
  mycloth::Options options = mycloth::options_from(scene);
  options.steps_per_frame = steps_per_frame;
  options.dt = scene.frame_interval() / steps_per_frame;
  return mycloth::make_setup(clothcmp::build_model(scene), options);
}

// At the scene's step the per-second law is CS184's factor exactly (the exponent
// dt / dt_scene is exactly 1); at another step it is (1 - f)^(dt / dt_scene), to the
// rounding of pow (a few ulps). Friction 1 keeps nothing and friction 0 everything.
TEST(PerSecondFriction, KeepFactorsFollowTheStep) {
  const clothcmp::SceneDef scene = friction_scene(StepLaw::per_second);
  const mycloth::Options options = mycloth::options_from(scene);
  EXPECT_EQ(options.friction_model, StepLaw::per_second);
  EXPECT_EQ(options.friction_reference_dt, scene.step_dt());

  const mycloth::Setup own = setup_at(scene, 30);
  ASSERT_EQ(own.sphere_keep.size(), 2u);
  ASSERT_EQ(own.plane_keep.size(), 2u);
  EXPECT_EQ(own.sphere_keep[0], 1.0 - 0.3);
  EXPECT_EQ(own.sphere_keep[1], 0.0);
  EXPECT_EQ(own.plane_keep[0], 1.0 - 0.5);
  EXPECT_EQ(own.plane_keep[1], 1.0);

  const mycloth::Setup half = setup_at(scene, 60);    // dt / dt_scene = 1/2
  const mycloth::Setup triple = setup_at(scene, 10);  // dt / dt_scene = 3
  EXPECT_NEAR(half.sphere_keep[0], std::sqrt(0.7), 4 * kEps);
  EXPECT_NEAR(half.plane_keep[0], std::sqrt(0.5), 4 * kEps);
  EXPECT_NEAR(triple.sphere_keep[0], 0.7 * 0.7 * 0.7, 4 * kEps);
  EXPECT_NEAR(triple.plane_keep[0], 0.125, 4 * kEps);
  for (const mycloth::Setup* setup : {&half, &triple}) {
    EXPECT_EQ(setup->sphere_keep[1], 0.0);
    EXPECT_EQ(setup->plane_keep[1], 1.0);
  }

  // per_step: 1 - f at every step.
  const clothcmp::SceneDef cs184 = friction_scene(StepLaw::per_step);
  for (const int steps : {10, 30, 60}) {
    const mycloth::Setup setup = setup_at(cs184, steps);
    EXPECT_EQ(setup.sphere_keep[0], 1.0 - 0.3);
    EXPECT_EQ(setup.plane_keep[0], 1.0 - 0.5);
  }
}

// One free point sliding at 1 m/s along +x for 1 s under gravity, damping 0, on a
// collider with friction 1e-4 (so that a measurable fraction survives); returns the
// fraction of its tangential (x) speed lost.
struct Slide {
  double lost = 0.0;
  long contacts = 0;  // steps on which the collider moved the point
  long steps = 0;
};

Slide slide(const clothcmp::Model& model, StepLaw law, int steps_per_frame,
            mycloth::PlaneContact contact = mycloth::PlaneContact::crossing) {
  mycloth::Options options = plain_options();
  options.damping_percent = 0.0;
  options.friction_model = law;
  options.plane_contact = contact;
  options.friction_reference_dt = model.frame_interval / 30;
  options.steps_per_frame = steps_per_frame;
  options.dt = model.frame_interval / steps_per_frame;
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  state.previous_position[0] = state.position[0] - Vec3(1.0 * setup.dt, 0.0, 0.0);
  Slide result;
  result.steps = std::lround(1.0 / setup.dt);
  for (long s = 0; s < result.steps; ++s) {
    mycloth::accumulate_forces(model, setup, state);
    mycloth::integrate_verlet(model, setup, state);
    const Vec3 free = state.position[0];
    mycloth::collide(model, setup, state);
    if (state.position[0] != free) ++result.contacts;
  }
  std::vector<Vec3> v(1);
  mycloth::velocities(setup, state, v);
  result.lost = 1.0 - v[0].x();
  return result;
}

// On top of a sphere of radius 1000 m (locally flat: over the 1 m slid, gravity's
// tangential part adds under 0.5 % of the speed, the same at both steps) the point is
// inside after every step, so it is in contact on every step. Measured, per_second:
// 23.2526 % lost at 30 and at 60 steps per frame, a relative change of 2.1e-6 (the ideal
// 1 - (1 - 1e-4)^2700 is 23.66 %); per_step: 23.25 % and 41.38 %, +78 %. Bound: under 1 %
// for per_second; more than 50 % for per_step, to show the test can tell.
TEST(PerSecondFriction, SlidingOnASphereLosesTheSameFractionAtHalfTheStep) {
  clothcmp::Model model = points({Vec3::Zero()});
  model.spheres = {{Vec3(0.0, -1000.0, 0.0), 1000.0, 1e-4}};
  const Slide coarse = slide(model, StepLaw::per_second, 30);
  const Slide fine = slide(model, StepLaw::per_second, 60);
  EXPECT_EQ(coarse.contacts, coarse.steps);
  EXPECT_EQ(fine.contacts, fine.steps);
  RecordProperty("lost_30", clothcmp::format_double(coarse.lost));
  RecordProperty("lost_60", clothcmp::format_double(fine.lost));
  EXPECT_GT(coarse.lost, 0.2);
  EXPECT_LT(std::fabs(fine.lost / coarse.lost - 1.0), 0.01);

  const Slide cs184_coarse = slide(model, StepLaw::per_step, 30);
  const Slide cs184_fine = slide(model, StepLaw::per_step, 60);
  EXPECT_EQ(cs184_coarse.lost, coarse.lost);  // the same law at the scene's step
  EXPECT_GT(cs184_fine.lost / cs184_coarse.lost - 1.0, 0.5);
}

// The same slide on a plane, starting at rest on it (at the surface offset). With
// CS184's crossing rule it is not in contact on every step: the plane acts only on a
// crossing and puts the point 1e-4 m above, which throws it up at about 1e-4 m / dt, so it
// hops (below). With resting contacts it stays at the offset, in contact on every step at
// either step. Measured, per_second and resting: 23.6631 % lost at 30 and at 60 steps per
// frame, a relative change of 5e-12 (the ideal 1 - (1 - 1e-4)^2700 to 1e-12; crossing
// instead: 27 and 12 contacts, 0.2696 % and 0.0600 %, -78 %). Bound: under 1 %.
TEST(PerSecondFriction, SlidingOnAPlaneLosesTheSameFractionAtHalfTheStep) {
  clothcmp::Model model = points({Vec3(0.0, kSurfaceOffset, 0.0)});
  model.planes = {{Vec3::Zero(), Vec3::UnitY(), 1e-4}};
  const auto resting = mycloth::PlaneContact::resting;
  const Slide coarse = slide(model, StepLaw::per_second, 30, resting);
  const Slide fine = slide(model, StepLaw::per_second, 60, resting);
  RecordProperty("lost_30", clothcmp::format_double(coarse.lost));
  RecordProperty("lost_60", clothcmp::format_double(fine.lost));
  EXPECT_EQ(coarse.contacts, coarse.steps);
  EXPECT_EQ(fine.contacts, fine.steps);
  EXPECT_GT(coarse.lost, 0.2);
  EXPECT_LT(std::fabs(fine.lost / coarse.lost - 1.0), 0.01)
      << "lost " << coarse.lost << " at 30 steps per frame (" << coarse.contacts << " contacts), "
      << fine.lost << " at 60 (" << fine.contacts << " contacts)";
}

// CS184's plane (per_step friction, crossing) is unchanged: stepped by the stage, the slide
// above is the plane rule as written out (plane_rule) bit for bit at every step, and it
// still hops: in contact on 27 of the 2700 steps at
// 30 steps per frame, 0.2696 % lost; at 60, 14 of 5400 and 0.1399 %.
TEST(PerSecondFriction, CS184sPlaneStillHopsOnACrossingOnly) {
  clothcmp::Model model = points({Vec3(0.0, kSurfaceOffset, 0.0)});
  model.planes = {{Vec3::Zero(), Vec3::UnitY(), 1e-4}};
  const Slide coarse = slide(model, StepLaw::per_step, 30);
  const Slide fine = slide(model, StepLaw::per_step, 60);
  EXPECT_EQ(coarse.contacts, 27);
  EXPECT_EQ(fine.contacts, 14);
  EXPECT_NEAR(coarse.lost, 0.002696, 5e-7);
  EXPECT_NEAR(fine.lost, 0.001399, 5e-7);

  mycloth::Options options = plain_options();
  options.damping_percent = 0.0;
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  state.previous_position[0] = state.position[0] - Vec3(setup.dt, 0.0, 0.0);
  for (int s = 0; s < 2700; ++s) {
    mycloth::accumulate_forces(model, setup, state);
    mycloth::integrate_verlet(model, setup, state);
    const Vec3 expected =
        plane_rule(model.planes[0], 1.0 - 1e-4, state.previous_position[0], state.position[0]);
    mycloth::collide(model, setup, state);
    ASSERT_EQ(state.position[0], expected) << "step " << s;
  }
}

// The run's options say whether its refinement on a plane measures step error alone.
TEST(PerSecondFriction, StepConsistentPlaneContactNeedsBothPerSecondLawAndResting) {
  mycloth::Options options;
  EXPECT_FALSE(mycloth::step_consistent_plane_contact(options));  // CS184's
  options.friction_model = StepLaw::per_second;
  EXPECT_FALSE(mycloth::step_consistent_plane_contact(options));  // still hops
  options.plane_contact = mycloth::PlaneContact::resting;
  EXPECT_TRUE(mycloth::step_consistent_plane_contact(options));
  options.friction_model = StepLaw::per_step;
  EXPECT_FALSE(mycloth::step_consistent_plane_contact(options));  // friction per step
  options.contact_rule = mycloth::ContactRule::bullet_deformable;
  EXPECT_TRUE(mycloth::step_consistent_plane_contact(options));
}

}  // namespace
