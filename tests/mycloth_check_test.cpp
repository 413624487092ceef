// The check stage (mycloth/check.cpp): a NaN or an infinity in any coordinate of any
// position stops the run, recording the first offending vertex, the simulated time and
// a reason; every finite state passes, however large, and -0.0 and subnormals too.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;
using Limits = std::numeric_limits<double>;

// 7 x 5 = 35 vertices (105 coordinates, not a multiple of any vector width), no spring
// forces and no cap (which would carry a NaN on to the vertex's neighbours).
clothcmp::SceneDef small_scene() {
  clothcmp::SceneDef scene;
  scene.cloth.num_width_points = 7;
  scene.cloth.num_height_points = 5;
  scene.cloth.enable_structural = false;
  scene.cloth.enable_shearing = false;
  scene.cloth.enable_bending = false;
  scene.mycloth.deformation_cap = false;
  scene.mycloth.self_collision = false;
  return scene;
}

struct Fixture {
  clothcmp::Model model = clothcmp::build_model(small_scene());
  mycloth::Options options = mycloth::options_from(small_scene());
  mycloth::State state = mycloth::make_state(model, options);
};

TEST(CheckFinite, FiniteStatesPass) {
  Fixture f;
  f.state.time = 0.5;
  EXPECT_TRUE(mycloth::check_finite(f.model, f.state));
  // Extreme finite values in every slot: the largest, the smallest subnormal, -0.0.
  const double values[] = {Limits::max(),         -Limits::max(), Limits::denorm_min(),
                           -Limits::denorm_min(), -0.0,           0.0,
                           Limits::min(),         1e300};
  for (std::size_t k = 0; k < f.state.position.size(); ++k) {
    for (int axis = 0; axis < 3; ++axis) {
      f.state.position[k][axis] = values[(3 * k + axis) % std::size(values)];
    }
  }
  EXPECT_TRUE(mycloth::check_finite(f.model, f.state));
  EXPECT_FALSE(f.state.failure.failed);
  EXPECT_EQ(f.state.failure.vertex, -1);
  EXPECT_TRUE(f.state.failure.reason.empty());
}

// Every vertex, every axis, NaN of either sign and both infinities.
TEST(CheckFinite, FindsNanAndInfinityInAnyCoordinate) {
  const double bad[] = {Limits::quiet_NaN(), -Limits::quiet_NaN(), Limits::signaling_NaN(),
                        Limits::infinity(), -Limits::infinity()};
  Fixture f;
  const int n = f.model.vertex_count();
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      for (const double value : bad) {
        mycloth::State state = f.state;
        state.time = 0.25;
        state.position[i][axis] = value;
        ASSERT_FALSE(mycloth::check_finite(f.model, state))
            << "vertex " << i << " axis " << axis << " value " << value;
        ASSERT_TRUE(state.failure.failed);
        ASSERT_EQ(state.failure.vertex, i);
        ASSERT_EQ(state.failure.time, 0.25);
        ASSERT_NE(state.failure.reason.find("non-finite"), std::string::npos)
            << state.failure.reason;
      }
    }
  }
}

// With several bad vertices, the first in index order is reported, whatever the axis.
TEST(CheckFinite, ReportsTheFirstVertex) {
  Fixture f;
  f.state.position[30].x() = Limits::infinity();
  f.state.position[4].z() = Limits::quiet_NaN();
  f.state.position[12].y() = -Limits::infinity();
  EXPECT_FALSE(mycloth::check_finite(f.model, f.state));
  EXPECT_EQ(f.state.failure.vertex, 4);
}

// Through step(): a NaN put into one vertex's previous position makes its new position
// NaN (no springs and no cap, so no other vertex sees it); the run stops at that step's time, and
// later steps change nothing.
TEST(CheckFinite, StepStopsTheRunWhenItGoesBad) {
  Fixture f;
  const mycloth::Setup setup = mycloth::make_setup(f.model, f.options);
  for (int s = 0; s < 5; ++s) mycloth::step(f.model, setup, f.state);
  ASSERT_FALSE(f.state.failure.failed);
  f.state.previous_position[17].y() = Limits::quiet_NaN();
  mycloth::step(f.model, setup, f.state);
  ASSERT_TRUE(f.state.failure.failed);
  EXPECT_EQ(f.state.failure.vertex, 17);
  EXPECT_EQ(f.state.failure.time, 6 * setup.dt);
  EXPECT_EQ(f.state.step_count, 6);
  const std::vector<Vec3> stopped = f.state.position;
  mycloth::step(f.model, setup, f.state);
  EXPECT_EQ(f.state.step_count, 6);
  EXPECT_EQ(f.state.time, 6 * setup.dt);
  for (int i = 0; i < f.model.vertex_count(); ++i) {
    if (i == 17) continue;  // NaN != NaN
    EXPECT_EQ(f.state.position[i], stopped[i]) << i;
  }
}

}  // namespace
