// The self-collision stage (mycloth/self_collision.cpp) groups points into boxes without
// sorting, skips boxes where no two points are close and tests squared distances first;
// it must give exactly what the plain algorithm gives, kept here as the stage was first
// written: keys sorted by (box key, index), then each point in index order against the
// points of its own box. Whole runs are stepped twice, once with each, and compared bit
// for bit after every step; each test also counts the steps on which self-collision moved
// a point, so that it cannot pass vacuously.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::Vec3;

// The plain stage.
namespace plain {

constexpr std::int64_t kCoordinateBias = std::int64_t{1} << 20;  // 21 bits per axis

bool box_key(const Vec3& p, const Vec3& box_size, std::uint64_t& key) {
  std::uint64_t packed = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const double box = std::floor(p[axis] / box_size[axis]);
    if (!(std::fabs(box) < static_cast<double>(kCoordinateBias))) return false;
    const auto biased =
        static_cast<std::uint64_t>(static_cast<std::int64_t>(box) + kCoordinateBias);
    packed = (packed << 21) | biased;
  }
  key = packed;
  return true;
}

void self_collide(const Model& model, const mycloth::Options& options, mycloth::State& state) {
  const int n = static_cast<int>(state.position.size());
  const Vec3& box_size = options.self_collision_box;
  std::vector<std::uint64_t> keys(n);
  std::vector<std::int32_t> order(n), bucket_begin(n), bucket_end(n);
  for (int i = 0; i < n; ++i) {
    if (!box_key(state.position[i], box_size, keys[i])) {
      state.failure = clothcmp::Failure::at(
          state.time, i, "position outside the self-collision hash range", "solver");
      return;
    }
    order[i] = i;
  }
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  });
  for (int begin = 0; begin < n;) {
    int end = begin + 1;
    while (end < n && keys[order[end]] == keys[order[begin]]) ++end;
    for (int slot = begin; slot < end; ++slot) {
      bucket_begin[order[slot]] = begin;
      bucket_end[order[slot]] = end;
    }
    begin = end;
  }
  const double reach = 2.0 * model.thickness;
  for (int i = 0; i < n; ++i) {
    if (model.pinned[i]) continue;
    Vec3 correction = Vec3::Zero();
    int count = 0;
    for (int slot = bucket_begin[i]; slot < bucket_end[i]; ++slot) {
      const int j = order[slot];
      if (j == i) continue;
      const Vec3 away = state.position[i] - state.position[j];
      const double distance = away.norm();
      if (distance < reach && distance > 0.0) {
        correction += (reach - distance) * (away / distance);
        ++count;
      }
    }
    if (count > 0) state.position[i] += correction / count / options.steps_per_frame;
  }
}

}  // namespace plain

SceneDef scene_named(const std::string& name) {
  return clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/" + name);
}

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

// One verlet step as mycloth::step takes it, with the stage or the plain one.
void step(const Model& model, const mycloth::Setup& setup, mycloth::State& state, bool use_plain) {
  mycloth::accumulate_forces(model, setup, state);
  mycloth::integrate_verlet(model, setup, state);
  if (use_plain) {
    plain::self_collide(model, setup.options, state);
  } else {
    mycloth::self_collide(model, setup.options, state);
  }
  if (!state.failure.failed) {
    if (!model.spheres.empty() || !model.planes.empty()) mycloth::collide(model, setup, state);
    if (setup.options.deformation_cap) mycloth::limit_deformation(model, setup, state);
  }
  state.step_count += 1;
  state.time = static_cast<double>(state.step_count) * setup.dt;
  if (!state.failure.failed) mycloth::check_finite(model, state);
}

// Steps the scene `steps` times both ways, comparing after every step. Returns the number
// of steps on which the plain stage moved a point.
int steps_with_moves(const SceneDef& scene, int steps) {
  const Model model = clothcmp::build_model(scene);
  mycloth::Options options = mycloth::options_from(scene);
  options.self_collision = true;
  const mycloth::Setup setup = mycloth::make_setup(model, options);
  mycloth::State fast = mycloth::make_state(model, options);
  mycloth::State reference = fast;
  int moved = 0;
  for (int i = 0; i < steps; ++i) {
    step(model, setup, fast, false);
    // The plain stage's effect alone, on the same input.
    mycloth::State before = reference;
    mycloth::accumulate_forces(model, setup, before);
    mycloth::integrate_verlet(model, setup, before);
    const std::vector<Vec3> input = before.position;
    plain::self_collide(model, options, before);
    if (!same_bits(before.position, input)) ++moved;
    step(model, setup, reference, true);
    EXPECT_EQ(fast.failure.failed, reference.failure.failed) << "step " << i;
    if (!same_bits(fast.position, reference.position) ||
        !same_bits(fast.previous_position, reference.previous_position)) {
      ADD_FAILURE() << "positions differ after step " << i;
      return moved;
    }
    if (reference.failure.failed) break;
  }
  return moved;
}

TEST(SelfCollisionExact, FoldingClothMatchesThePlainStageBitForBit) {
  // CS184's vertical cloth falls onto the plane and folds over itself (measured: the
  // stage moves points on 2733 of the 3000 steps, 1.1 s).
  EXPECT_GE(steps_with_moves(scene_named("cs184/selfCollision.json"), 3000), 2500);
}

TEST(SelfCollisionExact, DenseDrapeMatchesThePlainStageBitForBit) {
  // At 64x64 the grid spacing (1/63 m) is below 2 thickness (0.019 m): neighbours push
  // each other from the first step on, in boxes of about 3x3 points (measured: all 600
  // steps).
  SceneDef scene = scene_named("cs184/sphere.json");
  scene.cloth.num_width_points = 64;
  scene.cloth.num_height_points = 64;
  EXPECT_GE(steps_with_moves(scene, 600), 590);
}

TEST(SelfCollisionExact, PinnedAndOddGridsMatchThePlainStageBitForBit) {
  for (const auto& [nw, nh] :
       {std::pair{3, 7}, std::pair{17, 5}, std::pair{2, 40}, std::pair{40, 2}, std::pair{71, 9}}) {
    SceneDef scene = scene_named("cs184/pinned4.json");
    scene.cloth.num_width_points = nw;
    scene.cloth.num_height_points = nh;
    scene.cloth.pinned = {{0, 0}, {nw - 1, 0}};
    // Neighbours closer than 2 thickness = 1.2 grid spacings (measured: all 600 steps).
    scene.cloth.thickness =
        0.6 * std::min(scene.cloth.width / (nw - 1), scene.cloth.height / (nh - 1));
    SCOPED_TRACE(std::to_string(nw) + "x" + std::to_string(nh));
    EXPECT_GE(steps_with_moves(scene, 600), 500);
  }
}

TEST(SelfCollisionExact, OutOfRangeFailsAtTheSamePoint) {
  SceneDef scene = scene_named("cs184/sphere.json");
  scene.cloth.num_width_points = 8;
  scene.cloth.num_height_points = 8;
  const Model model = clothcmp::build_model(scene);
  mycloth::Options options = mycloth::options_from(scene);
  options.self_collision = true;
  for (const int far : {0, 5, 37, 63}) {
    mycloth::State fast = mycloth::make_state(model, options);
    fast.position[far].x() = 1e12;  // far outside the 21-bit box range
    fast.position[(far + 9) % 64].y() = -std::nan("");
    mycloth::State reference = fast;
    mycloth::self_collide(model, options, fast);
    plain::self_collide(model, options, reference);
    ASSERT_TRUE(fast.failure.failed);
    EXPECT_EQ(fast.failure.vertex, reference.failure.vertex);
    EXPECT_EQ(fast.failure.reason, reference.failure.reason);
    EXPECT_TRUE(same_bits(fast.position, reference.position));
  }
}

}  // namespace
