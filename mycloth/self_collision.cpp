// Stage 3: self-collision by spatial hashing (CS184 Cloth::self_collide).
// Space is cut into boxes of w = 3 width/nw along x, h = 3 height/nh along y and
// max(w, h) along z. Each point is tested against the other points of its OWN box (as in
// CS184, not the neighbouring boxes): every one closer than 2 thickness contributes
// (2 thickness - dist) along the direction away from it; the mean correction divided by
// the steps per frame moves the point. Points are visited in index order and see the
// corrections already made (Gauss-Seidel), against boxes assigned at the step's start.
//
// The box key is the exact triple of integer box coordinates packed into 64 bits (21 bits
// each), not a float hash as in CS184 solutions, so two boxes never share a key.
//
// How it is computed, with the same result bit for bit:
// - A point reads and moves only points of its own box, so boxes do not interact: they
//   are handled one after another, each box's points in index order.
// - Boxes are found without sorting: a point usually shares the box of the point before
//   it or of the point above it in the grid; otherwise a hash table from key to box
//   (never cleared: its entries carry the number of the pass that wrote them) finds or
//   opens it. Boxes are numbered in order of their first point.
// - A box in which no two points are closer than a bound a little above 2 thickness
//   (compared on squared distances, no square root) cannot move any point: it is skipped.
//   In the others, only the points within that bound go through CS184's exact test.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "mycloth/mycloth.h"
#include "mycloth/simd.h"
#include "mycloth/stage_scratch.h"

namespace mycloth {
namespace {

constexpr std::int64_t kCoordinateBias = std::int64_t{1} << 20;  // 21 bits per axis

// Packs box coordinates; false when a coordinate does not fit (position ~ 60 km away).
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

// box_key for every point; false when some point is out of range (then the keys are not
// all valid).
bool box_keys(const double* __restrict x, int n, const Vec3& box_size,
              std::uint64_t* __restrict keys) {
#if defined(__AVX512F__)
  const __m512d size[3] = {_mm512_set1_pd(box_size[0]), _mm512_set1_pd(box_size[1]),
                           _mm512_set1_pd(box_size[2])};
  const __m512d range = _mm512_set1_pd(static_cast<double>(kCoordinateBias));
  const __m512i bias = _mm512_set1_epi64(kCoordinateBias);
  __mmask8 outside = 0;
  for (int i = 0; i < n; i += 8) {
    const int count = std::min(8, n - i);
    const __mmask8 lanes = static_cast<__mmask8>((1u << count) - 1);
    __m512d p[3];
    simd::load_points(x + 3 * static_cast<std::ptrdiff_t>(i), count, p[0], p[1], p[2]);
    __m512i key = _mm512_setzero_si512();
    for (int axis = 0; axis < 3; ++axis) {
      const __m512d box = _mm512_roundscale_pd(_mm512_div_pd(p[axis], size[axis]),
                                               _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
      const __mmask8 fits = _mm512_cmp_pd_mask(_mm512_abs_pd(box), range, _CMP_LT_OQ);
      outside |= lanes & ~fits;
      // Out of range the key is not used; 0 keeps the conversion defined.
      const __m512i biased =
          _mm512_add_epi64(_mm512_cvttpd_epi64(_mm512_maskz_mov_pd(fits, box)), bias);
      key = _mm512_or_si512(_mm512_slli_epi64(key, 21), biased);
    }
    _mm512_mask_storeu_epi64(keys + i, lanes, key);
  }
  return outside == 0;
#else
  for (int i = 0; i < n; ++i) {
    if (!box_key(Vec3(x[3 * i], x[3 * i + 1], x[3 * i + 2]), box_size, keys[i])) return false;
  }
  return true;
#endif
}

// The group of `key`, opening a new one (numbered `count`) when it has none yet.
std::int32_t group_of(HashGroupScratch& g, std::uint64_t key, std::int32_t& count) {
  const std::size_t mask = g.table_key.size() - 1;
  std::size_t h = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 32) & mask;
  while (g.table_stamp[h] == g.stamp) {
    if (g.table_key[h] == key) return g.table_group[h];
    h = (h + 1) & mask;
  }
  g.table_stamp[h] = g.stamp;
  g.table_key[h] = key;
  g.table_group[h] = count;
  g.group_size[count] = 0;
  return count++;
}

// Squared distances of point (px, py, pz) to the `count` points at p*: a bit per point
// (from bit 0) when it is in (0, limit). (x_i - x_j)^2 + ... in the order of Eigen's
// squaredNorm, so a squared distance is that of CS184's test exactly.
std::uint64_t close_points(double px, double py, double pz, const double* __restrict x,
                           const double* __restrict y, const double* __restrict z, int count,
                           double limit) {
  std::uint64_t bits = 0;
#if defined(__AVX512F__)
  const __m512d ax = _mm512_set1_pd(px), ay = _mm512_set1_pd(py), az = _mm512_set1_pd(pz);
  const __m512d high = _mm512_set1_pd(limit), zero = _mm512_setzero_pd();
  for (int t = 0; t < count; t += 8) {
    const __mmask8 lanes = count - t >= 8 ? 0xff : static_cast<__mmask8>((1u << (count - t)) - 1);
    const __m512d dx = _mm512_sub_pd(ax, _mm512_maskz_loadu_pd(lanes, x + t));
    const __m512d dy = _mm512_sub_pd(ay, _mm512_maskz_loadu_pd(lanes, y + t));
    const __m512d dz = _mm512_sub_pd(az, _mm512_maskz_loadu_pd(lanes, z + t));
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                     _mm512_mul_pd(dz, dz));
    const __mmask8 close = _mm512_mask_cmp_pd_mask(
        _mm512_mask_cmp_pd_mask(lanes, d2, high, _CMP_LT_OQ), d2, zero, _CMP_GT_OQ);
    bits |= static_cast<std::uint64_t>(close) << t;
  }
#else
  for (int t = 0; t < count; ++t) {
    const double dx = px - x[t], dy = py - y[t], dz = pz - z[t];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < limit && d2 > 0.0) bits |= std::uint64_t{1} << t;
  }
#endif
  return bits;
}

// True when two of the `count` points at p* are closer than sqrt(limit) (and apart).
bool any_close_pair(const double* x, const double* y, const double* z, int count, double limit) {
#if defined(__AVX512F__)
  if (count <= 16) {
    // All points in two vectors per axis; each point against the later ones.
    const __mmask8 low = static_cast<__mmask8>((1u << std::min(count, 8)) - 1);
    const __mmask8 high = static_cast<__mmask8>((1u << std::max(count - 8, 0)) - 1);
    const __m512d x0 = _mm512_maskz_loadu_pd(low, x), x1 = _mm512_maskz_loadu_pd(high, x + 8);
    const __m512d y0 = _mm512_maskz_loadu_pd(low, y), y1 = _mm512_maskz_loadu_pd(high, y + 8);
    const __m512d z0 = _mm512_maskz_loadu_pd(low, z), z1 = _mm512_maskz_loadu_pd(high, z + 8);
    const __m512d bound = _mm512_set1_pd(limit), zero = _mm512_setzero_pd();
    const auto close = [&](__mmask8 lanes, __m512d px, __m512d py, __m512d pz, __m512d qx,
                           __m512d qy, __m512d qz) {
      const __m512d dx = _mm512_sub_pd(px, qx), dy = _mm512_sub_pd(py, qy);
      const __m512d dz = _mm512_sub_pd(pz, qz);
      const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                       _mm512_mul_pd(dz, dz));
      return _mm512_mask_cmp_pd_mask(_mm512_mask_cmp_pd_mask(lanes, d2, bound, _CMP_LT_OQ), d2,
                                     zero, _CMP_GT_OQ);
    };
    unsigned found = 0;
    for (int s = 0; s + 1 < count; ++s) {
      const unsigned later = ~0u << (s + 1);
      const __m512d px = _mm512_set1_pd(x[s]), py = _mm512_set1_pd(y[s]), pz = _mm512_set1_pd(z[s]);
      found |= close(static_cast<__mmask8>(low & later), px, py, pz, x0, y0, z0);
      if (count > 8) {
        found |= close(static_cast<__mmask8>(high & (later >> 8)), px, py, pz, x1, y1, z1);
      }
    }
    return found != 0;
  }
#endif
  for (int s = 0; s + 1 < count; ++s) {
    for (int t = s + 1; t < count; t += 64) {
      if (close_points(x[s], y[s], z[s], x + t, y + t, z + t, std::min(64, count - t), limit)) {
        return true;
      }
    }
  }
  return false;
}

// Groups the n points by box key, one group per box numbered by its first point: each
// point's group and rank in it, each group's size (the scratch sized for n on first
// use). Returns the number of groups.
std::int32_t group_by_box(int nw, const std::uint64_t* keys, int n, HashGroupScratch& g) {
  if (static_cast<int>(g.group.size()) != n) {
    g.group.assign(n, 0);
    g.group_size.assign(n, 0);
    g.rank.assign(n, 0);
    g.group_start.assign(n + 1, 0);
    g.sorted.assign(3 * static_cast<std::size_t>(n), 0.0);
    std::size_t table = 64;
    while (table < 2 * static_cast<std::size_t>(n)) table *= 2;
    g.table_key.assign(table, 0);
    g.table_group.assign(table, 0);
    g.table_stamp.assign(table, 0);
    g.stamp = 0;
  }
  if (++g.stamp == 0) {  // the stamps wrapped: forget every entry
    std::fill(g.table_stamp.begin(), g.table_stamp.end(), 0);
    g.stamp = 1;
  }
  std::int32_t* group = g.group.data();
  std::int32_t* size = g.group_size.data();
  std::int32_t* rank = g.rank.data();
  std::int32_t groups = 0;
  // The group of the current run of points with one key, and its size so far.
  std::int32_t current = group_of(g, keys[0], groups);
  std::int32_t current_size = 0;
  for (int i = 0; i < n; ++i) {
    if (i > 0 && keys[i] != keys[i - 1]) {
      size[current] = current_size;
      current = i >= nw && nw > 0 && keys[i] == keys[i - nw] ? group[i - nw]
                                                             : group_of(g, keys[i], groups);
      current_size = size[current];
    }
    group[i] = current;
    rank[i] = current_size++;
  }
  size[current] = current_size;
  return groups;
}

}  // namespace

void self_collide(const Model& model, const Options& options, State& state) {
  const int n = static_cast<int>(state.position.size());
  if (n == 0) return;
  SpatialHashScratch& hash = state.hash;
  HashGroupScratch& g = stage_scratch(state).hash;
  const Vec3& box_size = options.self_collision_box;

  if (!box_keys(state.position.data()->data(), n, box_size, hash.keys.data())) {
    for (int i = 0; i < n; ++i) {
      if (!box_key(state.position[i], box_size, hash.keys[i])) {
        state.failure = clothcmp::Failure::at(
            state.time, i, "position outside the self-collision hash range", "solver");
        return;
      }
    }
  }

  const std::int32_t groups = group_by_box(model.nw, hash.keys.data(), n, g);
  std::int32_t* group = g.group.data();
  std::int32_t* size = g.group_size.data();
  std::int32_t* rank = g.rank.data();
  // Slots: each group's points together, in index order.
  std::int32_t* start = g.group_start.data();
  start[0] = 0;
  for (std::int32_t k = 0; k < groups; ++k) start[k + 1] = start[k] + size[k];
  double* sx = g.sorted.data();
  double* sy = sx + n;
  double* sz = sy + n;
  for (int i = 0; i < n; ++i) {
    const std::int32_t slot = start[group[i]] + rank[i];
    hash.order[slot] = i;
    sx[slot] = state.position[i].x();
    sy[slot] = state.position[i].y();
    sz[slot] = state.position[i].z();
  }

  const double reach = 2.0 * model.thickness;
  // Squared distances at or above this bound give distances >= reach: no contribution.
  const double bound = reach * reach * (1.0 + 1e-12);
  for (std::int32_t k = 0; k < groups; ++k) {
    const int first = start[k], count = start[k + 1] - start[k];
    if (count < 2) continue;
    if (!any_close_pair(sx + first, sy + first, sz + first, count, bound)) continue;
    for (int s = first; s < first + count; ++s) {
      const int i = hash.order[s];
      if (model.pinned[i]) continue;
      Vec3 correction = Vec3::Zero();
      int close = 0;
      // The group's points in slots [first, first + count), 64 at a time.
      for (int t0 = first; t0 < first + count; t0 += 64) {
        std::uint64_t bits = close_points(sx[s], sy[s], sz[s], sx + t0, sy + t0, sz + t0,
                                          std::min(64, first + count - t0), bound);
        for (; bits != 0; bits &= bits - 1) {
          const int j = hash.order[t0 + std::countr_zero(bits)];
          if (j == i) continue;
          const Vec3 away = state.position[i] - state.position[j];
          const double distance = away.norm();
          // Coincident points have no direction to push along (CS184 would divide by zero).
          if (distance < reach && distance > 0.0) {
            correction += (reach - distance) * (away / distance);
            ++close;
          }
        }
      }
      if (close > 0) {
        state.position[i] += correction / close / options.steps_per_frame;
        sx[s] = state.position[i].x();
        sy[s] = state.position[i].y();
        sz[s] = state.position[i].z();
      }
    }
  }
}

}  // namespace mycloth
