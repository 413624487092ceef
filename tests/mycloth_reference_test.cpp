// mycloth's verlet integrator against the plain CS184 reference written from the note
// (tests/reference/cs184_reference.h), with self-collision off: the same mesh exactly,
// and the same positions to rounding (the target: ~1e-9 m after 10 frames, 1e-4 m after 3 s
// on the sphere scene).
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"
#include "tests/reference/cs184_reference.h"

namespace {

using clothcmp::Vec3;

clothcmp::SceneDef cs184_scene(const std::string& name) {
  clothcmp::SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/" + name + ".json");
  scene.mycloth.self_collision = false;
  return scene;
}

cs184_reference::SpringType reference_type(clothcmp::SpringKind kind) {
  switch (kind) {
    case clothcmp::SpringKind::structural:
      return cs184_reference::SpringType::structural;
    case clothcmp::SpringKind::shearing:
      return cs184_reference::SpringType::shearing;
    case clothcmp::SpringKind::bending:
      return cs184_reference::SpringType::bending;
  }
  return cs184_reference::SpringType::structural;
}

// Largest |x_mycloth - x_reference| over vertices after `steps` steps of both.
double max_difference_after(const clothcmp::SceneDef& scene, int steps) {
  const clothcmp::Model model = clothcmp::build_model(scene);
  const mycloth::Options options = mycloth::options_from(scene);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  cs184_reference::Cloth reference(scene, model);
  for (int s = 0; s < steps; ++s) {
    mycloth::step(model, setup, state);
    reference.simulate_step();
  }
  EXPECT_FALSE(state.failure.failed) << state.failure.reason;
  double worst = 0.0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    const Vec3& x = reference.point_masses()[i].position;
    EXPECT_TRUE(x.allFinite()) << "reference vertex " << i;
    worst = std::max(worst, (state.position[i] - x).norm());
  }
  return worst;
}

class Cs184Mesh : public ::testing::TestWithParam<std::string> {};

TEST_P(Cs184Mesh, EqualsReferenceExactly) {
  const clothcmp::SceneDef scene = cs184_scene(GetParam());
  const clothcmp::Model model = clothcmp::build_model(scene);
  const cs184_reference::Cloth reference(scene, model);

  ASSERT_EQ(model.vertex_count(), static_cast<int>(reference.point_masses().size()));
  EXPECT_EQ(mycloth::options_from(scene).dt, reference.dt());
  for (int i = 0; i < model.vertex_count(); ++i) {
    const cs184_reference::PointMass& pm = reference.point_masses()[i];
    EXPECT_EQ(model.initial_positions[i], pm.position) << "vertex " << i;
    EXPECT_EQ(model.mass[i], reference.mass()) << "vertex " << i;
    EXPECT_EQ(model.pinned[i] != 0, pm.pinned) << "vertex " << i;
  }
  ASSERT_EQ(model.springs.size(), reference.springs().size());
  for (std::size_t s = 0; s < model.springs.size(); ++s) {
    const clothcmp::Spring& ours = model.springs[s];
    const cs184_reference::Spring& theirs = reference.springs()[s];
    EXPECT_EQ(ours.a, theirs.a) << "spring " << s;
    EXPECT_EQ(ours.b, theirs.b) << "spring " << s;
    EXPECT_EQ(reference_type(ours.kind), theirs.type) << "spring " << s;
    EXPECT_EQ(ours.rest_length, theirs.rest_length) << "spring " << s;
  }
}

INSTANTIATE_TEST_SUITE_P(Starter, Cs184Mesh,
                         ::testing::Values("sphere", "plane", "pinned2", "pinned4",
                                           "selfCollision"));

class Cs184Scene : public ::testing::TestWithParam<std::string> {};

// 10 frames = 300 steps. Forces are summed in a different order (by grid direction
// instead of spring by spring), so the two agree to rounding, not bit for bit.
TEST_P(Cs184Scene, PositionsAgreeAfterTenFrames) {
  const clothcmp::SceneDef scene = cs184_scene(GetParam());
  const double difference = max_difference_after(scene, 10 * scene.steps_per_frame());
  RecordProperty("max_difference_m", clothcmp::format_double(difference));
  EXPECT_LT(difference, 1e-9) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Starter, Cs184Scene,
                         ::testing::Values("sphere", "plane", "pinned2", "pinned4"));

// The selfCollision cloth (here without self-collision) stands upright on the plane and
// buckles: measured, a 2e-16 m nudge of one bottom vertex in mycloth alone grows to
// 5e-5 m by 10 frames (300 steps), and mycloth and the reference, which differ only in
// rounding, are 1.2e-6 m apart there; 1e-9 m cannot hold. Held for 3 frames (90 steps),
// before the growth, where the two agree to ~1e-15 m.
TEST(Cs184Reference, UprightClothAgreesBeforeItBuckles) {
  const clothcmp::SceneDef scene = cs184_scene("selfCollision");
  EXPECT_LT(max_difference_after(scene, 3 * scene.steps_per_frame()), 1e-12);
}

// 3 s on the sphere scene: the cloth drapes and folds, so rounding differences grow
// (the note measures a 1e-12 m nudge growing to ~2e-6 m), but stay far below 1e-4 m.
TEST(Cs184Reference, SpherePositionsAgreeAfterThreeSeconds) {
  const clothcmp::SceneDef scene = cs184_scene("sphere");
  const int steps =
      static_cast<int>(3.0 * scene.simulation.frames_per_second) * scene.steps_per_frame();
  ASSERT_EQ(steps, 8100);
  const double difference = max_difference_after(scene, steps);
  RecordProperty("max_difference_m", clothcmp::format_double(difference));
  EXPECT_LT(difference, 1e-4);
}

// A soft cloth (ks 100 N/m) stretches past the cap within the first frames, so the cap
// and its spring order matter inside 10 frames (visiting the springs in reverse moves the
// result by ~2e-4 m).
TEST(Cs184Reference, SoftClothUnderTheCapAgrees) {
  for (const char* name : {"pinned2", "pinned4"}) {
    clothcmp::SceneDef scene = cs184_scene(name);
    scene.cloth.ks = 100.0;
    EXPECT_LT(max_difference_after(scene, 300), 1e-9) << name;
  }
}

// The cap runs over disabled springs too (CS184): with shearing and bending forces off
// the two must still agree, which fails if either skips disabled springs in the cap.
TEST(Cs184Reference, DisabledKindsStillCappedLikeReference) {
  clothcmp::SceneDef scene = cs184_scene("pinned2");
  scene.cloth.enable_shearing = false;
  scene.cloth.enable_bending = false;
  EXPECT_LT(max_difference_after(scene, 300), 1e-9);
}

}  // namespace
