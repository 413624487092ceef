// Stage 1: forces. Gravity on every point, then Hooke springs of the enabled kinds
// (CS184 Cloth::simulate, "compute total force acting on each point mass"):
//   F_a = -k (|d| - L) d/|d|,  F_b = -F_a,  d = x_a - x_b.
// The stage sums the same terms as CS184 but grouped by grid direction instead of
// vertex by vertex, so totals agree with CS184's to rounding, not bit for bit.
//
// Each point's total is, in this order: m g, then for each enabled direction in CS184's
// creation order, minus the force of its spring to the partner behind it and plus the
// force of the spring from the point ahead of it. accumulate_by_direction adds one
// direction at a time over the whole grid. With AVX-512, accumulate_by_rows gives the
// same totals in one pass down the grid: for each row it computes every direction's
// spring forces (one square root and one division per spring) and, in the same loop, sums
// the totals of the row two above, whose springs are then all known; the divider and the
// adders work side by side. Only three rows of positions and spring forces are kept, so
// the cost per point does not grow with the grid. A point without a spring in some
// direction reads +0 there, which leaves its total unchanged unless the total is -0; that
// happens only when m g is -0, and then the stage is redone direction by direction.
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

void add_spring_forces(const Model& model, std::span<const Vec3> position, std::span<Vec3> force) {
  for (const clothcmp::Spring& s : model.springs) {
    const double k = model.stiffness(s);
    if (k == 0.0) continue;
    const Vec3 d = position[s.a] - position[s.b];
    const double length = d.norm();
    const Vec3 f = (k * (length - s.rest_length) / length) * d;
    force[s.a] -= f;
    force[s.b] += f;
  }
}

namespace {

constexpr int kDirections = 6;

// CS184's spring directions in creation order: the partner of (x, y) is (x - dx, y - dy).
struct Direction {
  int dx, dy;
};
constexpr Direction kDirection[kDirections] = {{1, 0}, {0, 1}, {1, 1}, {-1, 1}, {2, 0}, {0, 2}};

// Forces g_j = c_j d_j of `count` springs with d_j = a_j - b_j, c_j = k (|d_j| - L_j) / |d_j|.
// Points are packed xyz triples (Vec3 arrays seen as doubles).
void row_spring_forces(const double* __restrict a, const double* __restrict b,
                       const double* __restrict rest, double k, int count, double* __restrict g) {
  for (int j = 0; j < count; ++j) {
    const double dx = a[3 * j] - b[3 * j];
    const double dy = a[3 * j + 1] - b[3 * j + 1];
    const double dz = a[3 * j + 2] - b[3 * j + 2];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double c = k * (length - rest[j]) / length;
    g[3 * j] = c * dx;
    g[3 * j + 1] = c * dy;
    g[3 * j + 2] = c * dz;
  }
}

// f[t] -= g[t] and f[t] += g[t] over n doubles.
void subtract(double* __restrict f, const double* __restrict g, int n) {
  for (int t = 0; t < n; ++t) f[t] -= g[t];
}
void add(double* __restrict f, const double* __restrict g, int n) {
  for (int t = 0; t < n; ++t) f[t] += g[t];
}

// The stage one direction at a time: each batch over the whole grid in turn.
void accumulate_by_direction(const Model& model, const Setup& setup, State& state) {
  const std::size_t n = state.position.size();
  for (std::size_t i = 0; i < n; ++i) state.force[i] = model.mass[i] * model.gravity;
  const double* x = state.position.data()->data();
  double* f = state.force.data()->data();
  double* g = state.row_force.data()->data();
  for (const ForceBatch& batch : setup.force_batches) {
    const int count = batch.x_end - batch.x_begin;
    const double* rest = batch.rest_length.data();
    for (int y = batch.y_begin; y < model.nh; ++y, rest += count) {
      const int first = model.index(batch.x_begin, y);
      row_spring_forces(x + 3 * first, x + 3 * (first - batch.offset), rest, batch.stiffness, count,
                        g);
      subtract(f + 3 * first, g, 3 * count);
      add(f + 3 * (first - batch.offset), g, 3 * count);
    }
  }
}

#if defined(__AVX512F__)
// Rows are cut into chunks of 8 points. The rings hold, per row slot (row % 3), the
// chunks -1 .. chunks (the two outer ones are +0 padding): positions as [axis][lane] and
// spring forces as [direction][axis][lane], so that every access in the loop is a base
// pointer plus a constant.
constexpr int kLanes = 8;
constexpr int kPositionChunk = 3 * kLanes;              // doubles
constexpr int kSpringChunk = kDirections * 3 * kLanes;  // doubles

// The first 64-byte boundary in v, which is allocated 8 doubles longer than needed.
double* aligned(std::vector<double>& v) {
  const auto address = reinterpret_cast<std::uintptr_t>(v.data());
  return v.data() + ((64 - address % 64) % 64) / sizeof(double);
}

void prepare(ForceScratch& scratch, int nw) {
  if (scratch.nw == nw) return;
  scratch.nw = nw;
  scratch.chunks = (nw + kLanes - 1) / kLanes;
  const std::size_t slots = 3 * static_cast<std::size_t>(scratch.chunks + 2);
  scratch.position.assign(slots * kPositionChunk + kLanes, 0.0);
  scratch.spring.assign(slots * kSpringChunk + kLanes, 0.0);
  // Per chunk and direction: the lanes with a spring, x_begin <= x < x_end.
  scratch.lanes.assign(static_cast<std::size_t>(scratch.chunks) * kDirections, 0);
  for (int c = 0; c < scratch.chunks; ++c) {
    for (int d = 0; d < kDirections; ++d) {
      const int x_begin = std::max(kDirection[d].dx, 0);
      const int x_end = nw + std::min(kDirection[d].dx, 0);
      for (int l = 0; l < kLanes; ++l) {
        const int x = kLanes * c + l;
        if (x >= x_begin && x < x_end) scratch.lanes[c * kDirections + d] |= 1u << l;
      }
    }
  }
}

// Everything one pass over a row needs.
struct RowPass {
  const double* position_row;       // packed triples of row y (when computing)
  double* position[3];              // ring slots of rows y, y - 1, y - 2: chunk 0
  double* spring[3];                // ring slots of rows y, y - 1, y - 2 (= r): chunk 0
  const double* rest[kDirections];  // row y's rest lengths indexed by x; null: no springs
  double stiffness[kDirections];
  const std::uint8_t* lanes;  // [chunk][direction]
  const double* mass;         // row r
  double gravity[3];
  double* force_row;  // packed triples of row r
  int nw = 0;
};

// Lanes x - dx of the chunk at `now`, from it and its neighbour `stride` doubles away.
template <int dx, int stride>
inline __m512d shifted(const double* now) {
  if constexpr (dx == 0) {
    return _mm512_load_pd(now);
  } else if constexpr (dx > 0) {
    return _mm512_castsi512_pd(
        _mm512_alignr_epi64(_mm512_castpd_si512(_mm512_load_pd(now)),
                            _mm512_castpd_si512(_mm512_load_pd(now - stride)), kLanes - dx));
  } else {
    return _mm512_castsi512_pd(
        _mm512_alignr_epi64(_mm512_castpd_si512(_mm512_load_pd(now + stride)),
                            _mm512_castpd_si512(_mm512_load_pd(now)), -dx));
  }
}

// Direction d's spring forces for one chunk of row y: row_spring_forces lane by lane,
// +0 where a point has no spring.
template <int d>
inline void chunk_springs(const RowPass& pass, int c, __m512d ax, __m512d ay, __m512d az,
                          double* out) {
  if (pass.rest[d] == nullptr) {
    for (int axis = 0; axis < 3; ++axis)
      _mm512_store_pd(out + (3 * d + axis) * kLanes, _mm512_setzero_pd());
    return;
  }
  constexpr int dx = kDirection[d].dx;
  const double* partner = pass.position[kDirection[d].dy] + c * kPositionChunk;
  const __mmask8 lanes = pass.lanes[c * kDirections + d];
  const __m512d ddx = _mm512_sub_pd(ax, shifted<dx, kPositionChunk>(partner));
  const __m512d ddy = _mm512_sub_pd(ay, shifted<dx, kPositionChunk>(partner + kLanes));
  const __m512d ddz = _mm512_sub_pd(az, shifted<dx, kPositionChunk>(partner + 2 * kLanes));
  const __m512d length = _mm512_sqrt_pd(_mm512_add_pd(
      _mm512_add_pd(_mm512_mul_pd(ddx, ddx), _mm512_mul_pd(ddy, ddy)), _mm512_mul_pd(ddz, ddz)));
  const __m512d rest = _mm512_maskz_loadu_pd(lanes, pass.rest[d] + kLanes * c);
  const __m512d k = _mm512_div_pd(
      _mm512_mul_pd(_mm512_set1_pd(pass.stiffness[d]), _mm512_sub_pd(length, rest)), length);
  _mm512_store_pd(out + (3 * d) * kLanes, _mm512_maskz_mul_pd(lanes, k, ddx));
  _mm512_store_pd(out + (3 * d + 1) * kLanes, _mm512_maskz_mul_pd(lanes, k, ddy));
  _mm512_store_pd(out + (3 * d + 2) * kLanes, _mm512_maskz_mul_pd(lanes, k, ddz));
}

// Direction d's two terms of one axis for one chunk of row r: minus the spring to the
// partner behind, plus the spring from the point ahead (row r + dy, x + dx).
template <int d>
inline __m512d chunk_terms(const RowPass& pass, int c, int axis, __m512d sum) {
  constexpr int dx = kDirection[d].dx;
  constexpr int dy = kDirection[d].dy;
  const int offset = (3 * d + axis) * kLanes;
  sum = _mm512_sub_pd(sum, _mm512_load_pd(pass.spring[2] + c * kSpringChunk + offset));
  const double* ahead = pass.spring[2 - dy] + c * kSpringChunk + offset;
  const __m512d term = shifted<-dx, kSpringChunk>(ahead);
  return _mm512_add_pd(sum, term);
}

// One pass along a row: with kCompute, row y's positions into the ring and its spring
// forces; with kSum, row r = y - 2's totals. Returns true when some m g_axis is -0.
template <bool kCompute, bool kSum>
bool row_pass(const RowPass& pass, int chunks) {
  __mmask8 negative_zero = 0;
  const __m512i minus_zero = _mm512_set1_epi64(std::int64_t{-1} << 63);
  for (int c = 0; c < chunks; ++c) {
    const int count = std::min(kLanes, pass.nw - kLanes * c);
    if constexpr (kCompute) {
      __m512d ax, ay, az;
      simd::load_points(pass.position_row + 3 * kLanes * c, count, ax, ay, az);
      double* own = pass.position[0] + c * kPositionChunk;
      _mm512_store_pd(own, ax);
      _mm512_store_pd(own + kLanes, ay);
      _mm512_store_pd(own + 2 * kLanes, az);
      double* out = pass.spring[0] + c * kSpringChunk;
      chunk_springs<0>(pass, c, ax, ay, az, out);
      chunk_springs<1>(pass, c, ax, ay, az, out);
      chunk_springs<2>(pass, c, ax, ay, az, out);
      chunk_springs<3>(pass, c, ax, ay, az, out);
      chunk_springs<4>(pass, c, ax, ay, az, out);
      chunk_springs<5>(pass, c, ax, ay, az, out);
    }
    if constexpr (kSum) {
      const __mmask8 points = static_cast<__mmask8>((1u << count) - 1);
      const __m512d m = _mm512_maskz_loadu_pd(points, pass.mass + kLanes * c);
      __m512d total[3];
      for (int axis = 0; axis < 3; ++axis) {
        __m512d sum = _mm512_mul_pd(m, _mm512_set1_pd(pass.gravity[axis]));
        negative_zero |= _mm512_mask_cmpeq_epi64_mask(points, _mm512_castpd_si512(sum), minus_zero);
        sum = chunk_terms<0>(pass, c, axis, sum);
        sum = chunk_terms<1>(pass, c, axis, sum);
        sum = chunk_terms<2>(pass, c, axis, sum);
        sum = chunk_terms<3>(pass, c, axis, sum);
        sum = chunk_terms<4>(pass, c, axis, sum);
        sum = chunk_terms<5>(pass, c, axis, sum);
        total[axis] = sum;
      }
      simd::store_points(pass.force_row + 3 * kLanes * c, count, total[0], total[1], total[2]);
    }
  }
  return negative_zero != 0;
}

// The whole stage in one pass down the grid (see the file comment). Returns true when
// some m g_axis is -0.
bool accumulate_by_rows(const Model& model, const ForceBatch* const* batch_of, State& state) {
  const int nw = model.nw;
  const int nh = model.nh;
  ForceScratch& scratch = stage_scratch(state).forces;
  prepare(scratch, nw);
  const int chunks = scratch.chunks;
  const std::size_t slot = static_cast<std::size_t>(chunks + 2);
  double* positions = aligned(scratch.position);
  double* springs = aligned(scratch.spring);
  // Chunk 0 of each row's ring slot.
  const auto position_slot = [&](int y) {
    return positions + ((y % 3) * slot + 1) * kPositionChunk;
  };
  const auto spring_slot = [&](int y) { return springs + ((y % 3) * slot + 1) * kSpringChunk; };

  const double* x = state.position.data()->data();
  double* force = state.force.data()->data();
  bool negative_zero = false;
  RowPass pass;
  pass.lanes = scratch.lanes.data();
  pass.nw = nw;
  for (int axis = 0; axis < 3; ++axis) pass.gravity[axis] = model.gravity[axis];
  for (int y = 0; y < nh + 2; ++y) {
    for (int back = 0; back < 3; ++back) {
      pass.position[back] = y >= back ? position_slot(y - back) : nullptr;
      pass.spring[back] = y >= back ? spring_slot(y - back) : nullptr;
    }
    const bool compute = y < nh;
    if (compute) {
      pass.position_row = x + 3 * static_cast<std::size_t>(y) * nw;
      for (int d = 0; d < kDirections; ++d) {
        const ForceBatch* batch = batch_of[d];
        pass.rest[d] = nullptr;
        if (batch == nullptr || y < batch->y_begin) continue;
        const int count = batch->x_end - batch->x_begin;
        pass.rest[d] = batch->rest_length.data() +
                       static_cast<std::ptrdiff_t>(y - batch->y_begin) * count - batch->x_begin;
        pass.stiffness[d] = batch->stiffness;
      }
    } else {
      // Past the last row: no springs reach back from here.
      std::fill_n(spring_slot(y) - kSpringChunk, slot * kSpringChunk, 0.0);
    }
    if (y >= 2) {
      pass.mass = model.mass.data() + static_cast<std::size_t>(y - 2) * nw;
      pass.force_row = force + 3 * static_cast<std::size_t>(y - 2) * nw;
    }
    if (compute && y >= 2) {
      negative_zero |= row_pass<true, true>(pass, chunks);
    } else if (compute) {
      row_pass<true, false>(pass, chunks);
    } else if (y >= 2) {
      negative_zero |= row_pass<false, true>(pass, chunks);
    }
  }
  return negative_zero;
}
#endif

}  // namespace

void accumulate_forces(const Model& model, const Setup& setup, State& state) {
#if defined(__AVX512F__)
  const int nw = model.nw;
  // Each enabled batch is one of CS184's directions.
  const ForceBatch* batch_of[kDirections] = {};
  bool by_rows = nw >= 1 && model.nh >= 1;
  for (const ForceBatch& batch : setup.force_batches) {
    bool found = false;
    for (int d = 0; d < kDirections && !found; ++d) {
      if (batch.y_begin == kDirection[d].dy &&
          batch.offset == kDirection[d].dy * nw + kDirection[d].dx && batch_of[d] == nullptr) {
        batch_of[d] = &batch;
        found = true;
      }
    }
    by_rows = by_rows && found;
  }
  if (by_rows && !accumulate_by_rows(model, batch_of, state)) return;
#endif
  accumulate_by_direction(model, setup, state);
}

}  // namespace mycloth
