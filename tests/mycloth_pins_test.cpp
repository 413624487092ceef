// Pinned vertices never move, bit for bit: not under forces, self-collision, colliders
// or the deformation cap.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Vec3;

clothcmp::SceneDef cs184_scene(const std::string& name) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/" + name + ".json");
}

// Steps the scene and checks the pinned vertices after every step; returns the largest
// distance any free vertex moved, to show the run really did something.
double run_and_check_pins(const clothcmp::SceneDef& scene, int steps) {
  const clothcmp::Model model = clothcmp::build_model(scene);
  EXPECT_FALSE(model.pinned_indices.empty());
  const mycloth::Options options = mycloth::options_from(scene);
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State state = mycloth::make_state(model, options);
  for (int s = 0; s < steps; ++s) {
    mycloth::step(model, setup, state);
    EXPECT_FALSE(state.failure.failed) << state.failure.reason;
    for (int i : model.pinned_indices) {
      const Vec3& x0 = model.initial_positions[i];
      // Bit-exact: == on each coordinate, not a tolerance.
      if (state.position[i] != x0 || state.previous_position[i] != x0) {
        ADD_FAILURE() << "pinned vertex " << i << " moved at step " << s + 1 << " to "
                      << state.position[i].transpose();
        return 0.0;
      }
    }
  }
  double moved = 0.0;
  for (int i = 0; i < model.vertex_count(); ++i) {
    moved = std::max(moved, (state.position[i] - model.initial_positions[i]).norm());
  }
  return moved;
}

// The starter scenes as they load: CS184 runs self-collision on them.
TEST(Pins, StarterScenesWithSelfCollision) {
  for (const char* name : {"pinned2", "pinned4"}) {
    const clothcmp::SceneDef scene = cs184_scene(name);
    ASSERT_TRUE(scene.mycloth.self_collision);
    EXPECT_GT(run_and_check_pins(scene, 300), 0.01) << name;
  }
}

TEST(Pins, StarterScenesWithoutSelfCollision) {
  for (const char* name : {"pinned2", "pinned4"}) {
    clothcmp::SceneDef scene = cs184_scene(name);
    scene.mycloth.self_collision = false;
    EXPECT_GT(run_and_check_pins(scene, 300), 0.01) << name;
  }
}

// Neighbours within the self-collision reach of a pin: with thickness 0.015 m, 2
// thickness = 0.03 m is more than the 0.0204 m grid spacing, so every pin has points
// that would push it from the first step.
TEST(Pins, SelfCollisionDoesNotPushPins) {
  clothcmp::SceneDef scene = cs184_scene("pinned4");
  scene.cloth.thickness = 0.015;
  ASSERT_LT(scene.cloth.width / (scene.cloth.num_width_points - 1), 2 * scene.cloth.thickness);
  EXPECT_GT(run_and_check_pins(scene, 300), 0.01);
}

// Colliders around and under the pins: a sphere holding a pinned corner inside it, a
// sphere the cloth sags onto, and a plane just below the pins that every free vertex
// crosses in the first steps. Pinned vertices are skipped by collisions.
TEST(Pins, CollidersDoNotMovePins) {
  for (bool self_collision : {false, true}) {
    clothcmp::SceneDef scene = cs184_scene("pinned4");
    scene.mycloth.self_collision = self_collision;
    scene.spheres.push_back({Vec3(0.0, 1.0, 0.0), 0.05, 0.3});  // contains pin (0, 0)
    scene.spheres.push_back({Vec3(0.5, 0.6, 0.5), 0.35, 0.5});  // under the sagging middle
    scene.planes.push_back({Vec3(0.0, 0.999, 0.0), Vec3::UnitY(), 0.5});
    EXPECT_GT(run_and_check_pins(scene, 300), 0.0) << "self-collision " << self_collision;
  }
}

// The deformation cap against pins: a very soft cloth stretches past the cap at once.
TEST(Pins, DeformationCapDoesNotMovePins) {
  clothcmp::SceneDef scene = cs184_scene("pinned2");
  scene.cloth.ks = 50.0;
  scene.mycloth.self_collision = false;
  EXPECT_GT(run_and_check_pins(scene, 600), 0.01);
}

}  // namespace
