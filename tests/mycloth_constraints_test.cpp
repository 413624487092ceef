// The deformation cap stage skips blocks of vertices whose springs are safely within
// their limits; it must give exactly what CS184's plain loop over every spring gives.
#include <gtest/gtest.h>

#include <string>

#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using namespace clothcmp;

SceneDef scene_named(const std::string& name) {
  return load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + name);
}

// Steps two states, one with the blocked cap stage and one with the plain loop, and
// counts the steps on which the cap moved anything (so the test cannot pass vacuously).
void expect_blocked_cap_is_exact(SceneDef scene, int steps, int min_steps_with_corrections) {
  scene.mycloth.self_collision = false;
  const Model model = build_model(scene);
  const mycloth::Setup setup = mycloth::make_setup(model, mycloth::options_from(scene));
  mycloth::State blocked = mycloth::make_state(model, setup.options);
  mycloth::State plain = blocked;
  int steps_with_corrections = 0;
  for (int i = 0; i < steps; ++i) {
    for (mycloth::State* state : {&blocked, &plain}) {
      mycloth::accumulate_forces(model, setup, *state);
      mycloth::integrate_verlet(model, setup, *state);
      mycloth::collide(model, setup, *state);
    }
    const std::vector<Vec3> before = plain.position;
    mycloth::limit_deformation(model, setup, blocked);
    mycloth::limit_deformation(model, setup.options.deformation_cap_ratio, plain);
    if (plain.position != before) ++steps_with_corrections;
    ASSERT_EQ(blocked.position, plain.position) << "step " << i;
  }
  EXPECT_GE(steps_with_corrections, min_steps_with_corrections);
}

TEST(BlockedCap, SphereDrapeMatchesThePlainLoopBitForBit) {
  // The cloth meets the sphere after about 950 steps; the cap works from then on.
  expect_blocked_cap_is_exact(scene_named("drape_sphere.json"), 2700, 300);
}

TEST(BlockedCap, SoftPinnedClothMatchesThePlainLoopBitForBit) {
  SceneDef scene = scene_named("cs184/pinned2.json");
  scene.cloth.ks = 100.0;  // soft: the cap acts on most steps
  expect_blocked_cap_is_exact(scene, 600, 300);
}

TEST(BlockedCap, OddGridsMatchThePlainLoopBitForBit) {
  for (const auto& [nw, nh] :
       {std::pair{3, 7}, std::pair{17, 5}, std::pair{2, 40}, std::pair{40, 2}}) {
    SceneDef scene = scene_named("cs184/pinned4.json");
    scene.cloth.num_width_points = nw;
    scene.cloth.num_height_points = nh;
    scene.cloth.pinned = {{0, 0}, {nw - 1, 0}};
    scene.cloth.ks = 20.0;
    SCOPED_TRACE(std::to_string(nw) + "x" + std::to_string(nh));
    expect_blocked_cap_is_exact(scene, 2700, 100);
  }
}

}  // namespace
