// Stage 3: self-collision by spatial hashing (CS184 Cloth::self_collide).
// Space is cut into boxes of w = 3 width/nw along x, h = 3 height/nh along y and
// max(w, h) along z. Each point is tested against the other points of its OWN box (as in
// CS184, not the neighbouring boxes): every one closer than 2 thickness contributes
// (2 thickness - dist) along the direction away from it; the mean correction divided by
// the steps per frame moves the point. Points are visited in index order and see the
// corrections already made (Gauss-Seidel), against boxes assigned at the step's start.
//
// The box key is the exact triple of integer box coordinates packed into 64 bits (21 bits
// each), not a float hash as in CS184 solutions, so two boxes never share a key. Boxes
// are found by sorting (key, index) pairs, which keeps each box's points in index order.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "mycloth/mycloth.h"

namespace mycloth {
namespace {

constexpr std::int64_t kCoordinateBias = std::int64_t{1} << 20;  // 21 bits per axis

// Packs box coordinates; false when a coordinate does not fit (position ~ 60 km away).
bool box_key(const Vec3& p, const Vec3& box_size, std::uint64_t& key) {
  std::uint64_t packed = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const double box = std::floor(p[axis] / box_size[axis]);
    if (!(std::fabs(box) < static_cast<double>(kCoordinateBias))) return false;
    const auto biased = static_cast<std::uint64_t>(static_cast<std::int64_t>(box) + kCoordinateBias);
    packed = (packed << 21) | biased;
  }
  key = packed;
  return true;
}

}  // namespace

void self_collide(const Model& model, const Options& options, State& state) {
  const int n = static_cast<int>(state.position.size());
  SpatialHashScratch& hash = state.hash;
  const Vec3& box_size = options.self_collision_box;

  for (int i = 0; i < n; ++i) {
    if (!box_key(state.position[i], box_size, hash.keys[i])) {
      state.failure = {true, state.time, i, "position outside the self-collision hash range"};
      return;
    }
    hash.order[i] = i;
  }
  std::sort(hash.order.begin(), hash.order.end(), [&](std::int32_t a, std::int32_t b) {
    return hash.keys[a] != hash.keys[b] ? hash.keys[a] < hash.keys[b] : a < b;
  });
  for (int begin = 0; begin < n;) {
    int end = begin + 1;
    while (end < n && hash.keys[hash.order[end]] == hash.keys[hash.order[begin]]) ++end;
    for (int slot = begin; slot < end; ++slot) {
      hash.bucket_begin[hash.order[slot]] = begin;
      hash.bucket_end[hash.order[slot]] = end;
    }
    begin = end;
  }

  const double reach = 2.0 * model.thickness;
  for (int i = 0; i < n; ++i) {
    if (model.pinned[i]) continue;
    Vec3 correction = Vec3::Zero();
    int count = 0;
    for (int slot = hash.bucket_begin[i]; slot < hash.bucket_end[i]; ++slot) {
      const int j = hash.order[slot];
      if (j == i) continue;
      const Vec3 away = state.position[i] - state.position[j];
      const double distance = away.norm();
      // Coincident points have no direction to push along (CS184 would divide by zero).
      if (distance < reach && distance > 0.0) {
        correction += (reach - distance) * (away / distance);
        ++count;
      }
    }
    if (count > 0) state.position[i] += correction / count / options.steps_per_frame;
  }
}

}  // namespace mycloth
