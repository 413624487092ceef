// Self-collision by spatial hashing (mycloth/self_collision.cpp), behaviour by behaviour:
// - two points closer than 2 thickness push apart along their line: each moves by the
//   mean of (2 thickness - d) over its close partners, divided by the steps per frame,
//   in index order, each seeing the moves already made;
// - only points in the same hash box interact (CS184's rule), never across a box face;
// - pinned points do not move (they still push the others);
// - coincident points are skipped (no direction to push along);
// - a position outside the hash range (~60 km for CS184's cloth) stops the run with a
//   failure instead of wrapping into another box.
// (mycloth_self_collision_exact_test holds the optimised stage bit for bit to a plain one.)
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;

constexpr double kThickness = 0.01;  // m: points interact closer than 0.02 m
constexpr double kBox = 0.06;        // m, hash box edge (CS184's 3 * 1 m / 50)
constexpr int kStepsPerFrame = 30;
// Positions are below 1 m, where one rounding is 1.1e-16 m; each move is a few of them.
constexpr double kRounding = 1e-15;

clothcmp::Model points(const std::vector<Vec3>& x) {
  clothcmp::Model m;
  m.nw = static_cast<int>(x.size());
  m.nh = 1;
  m.initial_positions = x;
  m.mass.assign(x.size(), 1.0);
  m.inverse_mass.assign(x.size(), 1.0);
  m.pinned.assign(x.size(), 0);
  m.kind_enabled = {false, false, false};
  m.thickness = kThickness;
  return m;
}

mycloth::Options hash_options() {
  mycloth::Options options;
  options.self_collision = true;
  options.self_collision_box = Vec3(kBox, kBox, kBox);
  options.steps_per_frame = kStepsPerFrame;
  options.deformation_cap = false;
  return options;
}

// One self-collision stage on the model's initial positions.
mycloth::State collide_once(const clothcmp::Model& model,
                            const mycloth::Options& options = hash_options()) {
  mycloth::State state = mycloth::make_state(model, options);
  mycloth::self_collide(model, options, state);
  return state;
}

// Inside one box: every coordinate in [0.01, 0.05) of the box [0, 0.06).
TEST(SelfCollision, TwoClosePointsPushApartAlongTheirLine) {
  const Vec3 a(0.020, 0.030, 0.025);
  const Vec3 b = a + Vec3(0.004, 0.006, -0.003);  // d = 0.00781 m < 0.02 m
  const clothcmp::Model model = points({a, b});
  const mycloth::State state = collide_once(model);
  ASSERT_FALSE(state.failure.failed);

  const double reach = 2.0 * kThickness;
  const double d = (a - b).norm();
  // Point 0 first, away from point 1: (2t - d) / steps per frame along (a - b) / d.
  const Vec3 a_new = a + (reach - d) * (a - b) / d / kStepsPerFrame;
  // Point 1 then sees point 0 where it now is, at d' = d + (2t - d) / 30, still within reach.
  const double d1 = (b - a_new).norm();
  ASSERT_LT(d1, reach);
  const Vec3 b_new = b + (reach - d1) * (b - a_new) / d1 / kStepsPerFrame;
  EXPECT_LE((state.position[0] - a_new).norm(), kRounding);
  EXPECT_LE((state.position[1] - b_new).norm(), kRounding);
  // Along the line: both moves parallel to a - b, outward.
  const Vec3 line = (a - b).normalized();
  EXPECT_LE((state.position[0] - a).cross(line).norm(), kRounding);
  EXPECT_LE((state.position[1] - b).cross(line).norm(), kRounding);
  EXPECT_GT((state.position[0] - a).dot(line), 0.0);
  EXPECT_LT((state.position[1] - b).dot(line), 0.0);
  // The size of the first move: (2t - d) / 30 = 4.06e-4 m.
  EXPECT_NEAR((state.position[0] - a).norm(), (reach - d) / kStepsPerFrame, kRounding);
}

// The move is the mean over the close partners ("count"), divided by the steps per frame;
// a partner beyond 2 thickness does not count.
TEST(SelfCollision, MoveIsTheMeanOverClosePartners) {
  const Vec3 centre(0.03, 0.03, 0.03);
  const Vec3 left = centre - Vec3(0.010, 0.0, 0.0);   // 0.010 m away
  const Vec3 above = centre + Vec3(0.0, 0.005, 0.0);  // 0.005 m away
  const Vec3 far = centre + Vec3(0.0, 0.0, 0.0201);   // beyond reach
  const clothcmp::Model model = points({centre, left, above, far});
  const mycloth::State state = collide_once(model);
  const double reach = 2.0 * kThickness;
  const Vec3 correction =
      (reach - 0.010) * Vec3(1.0, 0.0, 0.0) + (reach - 0.005) * Vec3(0.0, -1.0, 0.0);
  EXPECT_LE((state.position[0] - (centre + correction / 2.0 / kStepsPerFrame)).norm(), kRounding);
  EXPECT_EQ(state.position[3], far);  // nothing within its reach
  // Steps per frame divide the move: at 10, three times as far.
  mycloth::Options ten = hash_options();
  ten.steps_per_frame = 10;
  const mycloth::State faster = collide_once(model, ten);
  EXPECT_NEAR((faster.position[0] - centre).norm(), 3.0 * (state.position[0] - centre).norm(),
              kRounding);
}

// Two points 0.2 mm apart on either side of the box face x = 0.06 m do not see each other;
// the same pair moved inside one box does. Likewise across y, z, and the face at 0 between
// negative and positive coordinates.
TEST(SelfCollision, PointsInDifferentBoxesDoNotInteract) {
  const Vec3 inside(0.03, 0.03, 0.03);
  for (int axis = 0; axis < 3; ++axis) {
    for (const double face : {kBox, 0.0}) {
      Vec3 a = inside, b = inside;
      a[axis] = face - 0.0001;
      b[axis] = face + 0.0001;
      const clothcmp::Model across = points({a, b});
      const mycloth::State state = collide_once(across);
      EXPECT_EQ(state.position[0], a) << "axis " << axis << " face " << face;
      EXPECT_EQ(state.position[1], b) << "axis " << axis << " face " << face;

      Vec3 c = a, e = b;
      c[axis] = face + 0.0001;
      e[axis] = face + 0.0003;
      const mycloth::State same = collide_once(points({c, e}));
      EXPECT_NE(same.position[0], c) << "axis " << axis << " face " << face;
      EXPECT_NE(same.position[1], e) << "axis " << axis << " face " << face;
    }
  }
}

// A pinned point stays put, bit for bit, but still pushes its free neighbour, which (being
// the only one to move) moves by the full (2t - d) / steps per frame.
TEST(SelfCollision, PinnedPointsDoNotMove) {
  const Vec3 a(0.03, 0.03, 0.03), b(0.03, 0.036, 0.03);  // 6 mm apart
  for (const int pinned : {0, 1}) {
    clothcmp::Model model = points({a, b});
    model.pinned[pinned] = 1;
    model.inverse_mass[pinned] = 0.0;
    model.pinned_indices = {pinned};
    const mycloth::State state = collide_once(model);
    const int other = 1 - pinned;
    EXPECT_EQ(state.position[pinned], model.initial_positions[pinned]);
    const Vec3 away = (model.initial_positions[other] - model.initial_positions[pinned]) / 0.006;
    EXPECT_LE((state.position[other] -
               (model.initial_positions[other] + (0.02 - 0.006) * away / kStepsPerFrame))
                  .norm(),
              kRounding);
  }
  // Both pinned: nothing moves.
  clothcmp::Model both = points({a, b});
  both.pinned = {1, 1};
  both.pinned_indices = {0, 1};
  const mycloth::State state = collide_once(both);
  EXPECT_EQ(state.position, both.initial_positions);
}

// Coincident points have no direction to push along: they are skipped (CS184 would divide
// by zero), and a third point near them still counts for each.
TEST(SelfCollision, CoincidentPointsAreSkipped) {
  const Vec3 a(0.03, 0.03, 0.03);
  const mycloth::State pair = collide_once(points({a, a}));
  EXPECT_EQ(pair.position[0], a);
  EXPECT_EQ(pair.position[1], a);

  const Vec3 c = a + Vec3(0.005, 0.0, 0.0);
  const mycloth::State three = collide_once(points({a, a, c}));
  for (const Vec3& x : three.position) EXPECT_TRUE(x.allFinite());
  // Point 0 is pushed by point 2 alone: count 1, along -x.
  EXPECT_LE((three.position[0] - (a - Vec3((0.02 - 0.005) / kStepsPerFrame, 0.0, 0.0))).norm(),
            kRounding);
  // Point 1 now sees point 0 (moved, so no longer coincident) and point 2.
  EXPECT_NE(three.position[1], a);
}

// Box coordinates are packed in 21 bits each: |floor(p / box)| < 2^20. For CS184's cloth
// (box 0.06 m) that is 2^20 * 0.06 m = 62.9 km from the origin. A point at or beyond it
// stops the run, naming the vertex, before any point moves; one just inside is fine.
TEST(SelfCollision, FarPositionStopsTheRunInsteadOfWrapping) {
  const clothcmp::SceneDef cs184;  // 1 m cloth, 50 x 50 points
  const mycloth::Options options = mycloth::options_from(cs184);
  ASSERT_NEAR(options.self_collision_box.x(), kBox, 1e-15);
  const double limit = std::ldexp(1.0, 20) * kBox;  // m
  ASSERT_NEAR(limit, 62914.56, 1e-6);

  const Vec3 a(0.03, 0.03, 0.03), b(0.03, 0.036, 0.03);  // a close pair, to show no move
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      SCOPED_TRACE("axis " + std::to_string(axis) + " sign " + std::to_string(sign));
      Vec3 far = a;
      far[axis] = sign * (limit + kBox);  // one box beyond
      clothcmp::Model model = points({a, b, far});
      const mycloth::State state = collide_once(model);
      EXPECT_TRUE(state.failure.failed);
      EXPECT_EQ(state.failure.vertex, 2);
      EXPECT_NE(state.failure.reason.find("outside the self-collision hash range"),
                std::string::npos)
          << state.failure.reason;
      EXPECT_EQ(state.position, model.initial_positions);  // stopped before moving any

      // 2^21 boxes away would land on the same packed key as the origin's box if the
      // coordinate wrapped: still a failure, not a collision with point 0.
      Vec3 wrapped = a;
      wrapped[axis] += sign * std::ldexp(1.0, 21) * kBox;
      EXPECT_TRUE(collide_once(points({a, wrapped})).failure.failed);

      // Just inside the range: no failure.
      Vec3 near = a;
      near[axis] = sign * (limit - 2.0 * kBox);
      EXPECT_FALSE(collide_once(points({a, b, near})).failure.failed);
    }
  }
  // A NaN position cannot be boxed either.
  EXPECT_TRUE(collide_once(points({a, Vec3(0.0, std::nan(""), 0.0)})).failure.failed);
}

// Through step(): the failure stops the run, and is dated like every other failure of a
// step. KNOWN ISSUE (reported, fails): check_finite dates a failure at the end of the
// step that produced it (state.time after the step, mycloth_check_test), self_collide at
// its start (state.time before step() advances it), so the same step n is reported as
// n dt by one stage and (n - 1) dt by the other.
TEST(SelfCollision, StepStopsOnAFarPosition) {
  clothcmp::SceneDef scene;
  scene.cloth.num_width_points = 4;
  scene.cloth.num_height_points = 4;
  const clothcmp::Model model = clothcmp::build_model(scene);
  const mycloth::Options options = mycloth::options_from(scene);
  ASSERT_TRUE(options.self_collision);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  mycloth::step(model, setup, state);
  ASSERT_FALSE(state.failure.failed);
  // Moving at 1e6 m per step: Verlet carries it 998 km out, past this cloth's range of
  // 2^20 * 0.75 m = 786 km (its springs move its neighbours by only ~70 m).
  state.previous_position[5].x() = state.position[5].x() - 1e6;
  mycloth::step(model, setup, state);
  mycloth::step(model, setup, state);
  EXPECT_TRUE(state.failure.failed);
  EXPECT_EQ(state.failure.vertex, 5);
  const std::int64_t steps = state.step_count;
  EXPECT_EQ(steps, 2);  // the third step did nothing
  mycloth::step(model, setup, state);
  EXPECT_EQ(state.step_count, steps);
  // Step 2 failed: check_finite would say 2 dt.
  EXPECT_EQ(state.failure.time, 2 * setup.dt);
}

}  // namespace
