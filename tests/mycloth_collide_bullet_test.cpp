// Bullet's deformable contact rule (mycloth/collide_bullet.cpp), case by case against the
// closed forms of Bullet 3.24's node contact with a static body (one contact per node,
// split impulse on, erp 0.06, the push at most 0.1 m/s):
// - no contact unless the prediction q = x + v* dt is inside;
// - sliding: v = v* + D n - mu D t, sticking: v = -b n, with D = -(v*.n + b), b = max(g, 0)/dt;
// - a vertex inside gets a position-only push s = n min(0.06 (-g) / dt, 0.1);
// - a contact that separates (v*.n + b > 0) changes no velocity, but its push is taken
//   from the velocity, as Bullet's solve leaves it;
// - a point sliding on a plane loses the same speed at any step (Coulomb friction).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/model.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;

constexpr double kDt = 1.0 / 2700.0;
constexpr double kFriction = 0.3;

// One free 1 kg point and a floor y = 0 (friction 0.3), stepped by the stage alone.
struct Floor {
  clothcmp::Model model;
  mycloth::Options options;
  Floor() {
    model.nw = 1;
    model.nh = 1;
    model.initial_positions = {Vec3::Zero()};
    model.mass = {1.0};
    model.inverse_mass = {1.0};
    model.pinned = {0};
    model.kind_enabled = {false, false, false};
    clothcmp::PlaneDef floor;
    floor.friction = kFriction;
    model.planes = {floor};
    options.integrator = clothcmp::Integrator::symplectic_euler;
    options.contact_rule = mycloth::ContactRule::bullet_deformable;
    options.deformation_cap = false;
    options.self_collision = false;
    options.dt = kDt;
  }
  // The stage on a point at x whose integrator left velocity v (and q = x + v dt).
  mycloth::State after(const Vec3& x, const Vec3& v) const {
    const mycloth::Setup setup = mycloth::make_setup(model, options);
    mycloth::State state = mycloth::make_state(model, options);
    state.previous_position = {x};
    state.velocity = {v};
    state.position = {x + v * kDt};
    state.predicted_position = state.position;
    mycloth::collide_bullet_deformable(model, setup, state);
    return state;
  }
};

void expect_near(const Vec3& a, const Vec3& b, double tolerance = 1e-12) {
  EXPECT_NEAR(a.x(), b.x(), tolerance);
  EXPECT_NEAR(a.y(), b.y(), tolerance);
  EXPECT_NEAR(a.z(), b.z(), tolerance);
}

TEST(BulletContact, APredictionOutsideIsNoContact) {
  const Floor floor;
  const Vec3 x(0, 0.01, 0), v(1, -1, 0);  // q is 9.6 mm above the floor
  const mycloth::State s = floor.after(x, v);
  expect_near(s.velocity[0], v, 0);
  expect_near(s.position[0], x + v * kDt, 0);
}

TEST(BulletContact, SlidingKeepsTheTangentLessMuTimesTheNormalChange) {
  const Floor floor;
  const Vec3 x(0, 0, 0), v(1, -0.5, 0);  // on the surface: g = 0, D = 0.5, |v_t| 1 > 0.15
  const mycloth::State s = floor.after(x, v);
  expect_near(s.velocity[0], Vec3(1 - kFriction * 0.5, 0, 0));
  expect_near(s.position[0], x + s.velocity[0] * kDt);
}

TEST(BulletContact, InsideTheFrictionConeItSticks) {
  const Floor floor;
  const mycloth::State s = floor.after(Vec3(0, 0, 0), Vec3(0.1, -0.5, 0));  // 0.1 <= 0.15
  expect_near(s.velocity[0], Vec3::Zero());
  expect_near(s.position[0], Vec3::Zero());
}

TEST(BulletContact, AnApproachingPointLandsOnTheSurface) {
  const Floor floor;
  // 1 mm above, at 10 m/s down: b = g / dt = 2.7 m/s may remain, so it ends on the floor.
  const mycloth::State s = floor.after(Vec3(0.2, 0.001, 0), Vec3(0, -10, 0));
  expect_near(s.velocity[0], Vec3(0, -0.001 / kDt, 0), 1e-9);
  expect_near(s.position[0], Vec3(0.2, 0, 0), 1e-15);
}

TEST(BulletContact, APointInsideIsPushedOutThroughItsPositionOnly) {
  const Floor floor;
  // 1 mm deep: 0.06 x 1 mm / dt = 0.162 m/s, capped at 0.1 m/s.
  const Vec3 x(0, -0.001, 0);
  const mycloth::State held = floor.after(x, Vec3(0, -0.1, 0));
  expect_near(held.velocity[0], Vec3::Zero());
  expect_near(held.position[0], x + Vec3(0, 0.1, 0) * kDt);
  // 0.01 mm deep: 0.06 x 0.01 mm / dt = 0.0162 m/s.
  const Vec3 shallow(0, -1e-5, 0);
  expect_near(floor.after(shallow, Vec3::Zero()).position[0],
              shallow + Vec3(0, 0.06 * 1e-5 / kDt, 0) * kDt, 1e-15);
  // Moving out slowly: the contact separates, the point keeps its prediction and the
  // push is taken from its velocity.
  const Vec3 out(0, 0.001, 0);
  const mycloth::State separating = floor.after(x, out);
  expect_near(separating.position[0], x + out * kDt);
  expect_near(separating.velocity[0], out - Vec3(0, 0.1, 0));
}

TEST(BulletContact, PinnedPointsAreLeftAlone) {
  Floor floor;
  floor.model.pinned = {1};
  const mycloth::State s = floor.after(Vec3(0, 0, 0), Vec3(0, -1, 0));
  expect_near(s.velocity[0], Vec3(0, -1, 0), 0);
}

// The speed lost by a point on the floor sliding at 1 m/s for 1 s under gravity, friction
// 0.01, no damping, stepped whole (symplectic Euler, then the contact).
double slide_loss(int steps_per_frame) {
  Floor floor;
  floor.model.planes[0].friction = 0.01;
  floor.options.damping_percent = 0.0;
  floor.options.steps_per_frame = steps_per_frame;
  floor.options.dt = floor.model.frame_interval / steps_per_frame;
  const mycloth::Setup setup = mycloth::make_setup(floor.model, floor.options);
  mycloth::State state = mycloth::make_state(floor.model, floor.options);
  state.velocity[0] = Vec3(1.0, 0.0, 0.0);
  const long steps = std::lround(1.0 / setup.dt);
  for (long s = 0; s < steps; ++s) mycloth::step(floor.model, setup, state);
  return 1.0 - state.velocity[0].x();
}

// Bullet's rule is Coulomb friction on velocities, and a point resting on the floor is in
// contact on every step, so a slide loses the same speed at any step: a refined run's
// contacts mean what the run's own do (mycloth::step_consistent_plane_contact). Coulomb's
// mu g t is 0.098 m/s. Measured: 0.098 m/s at 30 and at 60 steps per frame (to 5e-14), the
// same to the last bit. Bounds: mu g t to 1e-9 m/s; under 1 % change.
TEST(BulletContact, ASlideLosesTheSameSpeedAtHalfTheStep) {
  const double coarse = slide_loss(30);
  const double fine = slide_loss(60);
  EXPECT_NEAR(coarse, 0.01 * 9.8, 1e-9);
  EXPECT_LT(std::fabs(fine / coarse - 1.0), 0.01);
}

}  // namespace
