// Stage 5: deformation limit (Provot 1995, "Deformation constraints in a mass-spring
// model to describe rigid cloth behavior"). A spring longer than max_ratio x rest is
// shortened to that length: each end moves half the excess, or the free end all of it
// when the other is pinned. Springs are visited in CS184's creation order, every kind
// whether or not its force is enabled, each correction seeing the previous ones.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "mycloth/mycloth.h"
#include "mycloth/stage_scratch.h"

namespace mycloth {
namespace {

// Squared lengths below the squared limit by more than rounding cannot be over the
// limit; CS184's own test |d| > max decides the rest.
constexpr double kSafelyInside = 1.0 - 1e-12;

// CS184's cap on one spring whose squared safe length is `limit` (kSafelyInside times
// the squared maximum length). Returns true when it shortened the spring, by `excess`.
inline bool cap_spring(const Model& model, double max_ratio, double limit,
                       const clothcmp::Spring& s, std::vector<Vec3>& x, double& excess) {
  const Vec3 d = x[s.a] - x[s.b];
  const double length2 = d.squaredNorm();
  if (length2 < limit) return false;
  const double max_length = max_ratio * s.rest_length;
  const double length = std::sqrt(length2);
  if (!(length > max_length)) return false;
  const bool a_pinned = model.pinned[s.a], b_pinned = model.pinned[s.b];
  if (a_pinned && b_pinned) return false;
  excess = length - max_length;
  const Vec3 correction = excess * (d / length);
  if (a_pinned) {
    x[s.b] += correction;
  } else if (b_pinned) {
    x[s.a] -= correction;
  } else {
    x[s.a] -= 0.5 * correction;
    x[s.b] += 0.5 * correction;
  }
  return true;
}

inline bool cap_spring(const Model& model, double max_ratio, const clothcmp::Spring& s,
                       std::vector<Vec3>& x) {
  const double max_length = max_ratio * s.rest_length;
  double excess = 0.0;
  return cap_spring(model, max_ratio, kSafelyInside * (max_length * max_length), s, x, excess);
}

// A spring whose squared length is below kNear times its squared safe length is "far"
// from its limit: its length is below sqrt(kNear) = 0.99 of the safe length.
constexpr double kNear = 0.9801;

// For v in [begin, n): bit d of check[v] is set when |x_v - x_(v - offset[d])|^2 >=
// kNear limit[d][v]: the spring of v in direction d is near its limit or over it. Returns
// the smallest limit. p* hold the positions as structure of arrays, readable 2 nw slots
// before vertex 0 (zeros there: no vertex has a spring to before the grid, so its limit
// is +inf and the bit stays clear).
double flag_springs(const CapLayout& cap, const double* __restrict px, const double* __restrict py,
                    const double* __restrict pz, int begin, int n, std::uint8_t* __restrict check) {
  double smallest = std::numeric_limits<double>::infinity();
#if defined(__AVX512F__)
  const __m512d near = _mm512_set1_pd(kNear);
  __m512d least[CapLayout::kDirections];  // one per direction: six short chains of min
  for (__m512d& l : least) l = _mm512_set1_pd(smallest);
  for (int v = begin; v < n; v += 8) {
    const __mmask8 lanes = v + 8 <= n ? 0xff : static_cast<__mmask8>((1u << (n - v)) - 1);
    // Positions are padded past both ends; only the limits need the lane mask.
    const __m512d ax = _mm512_loadu_pd(px + v);
    const __m512d ay = _mm512_loadu_pd(py + v);
    const __m512d az = _mm512_loadu_pd(pz + v);
    __m128i bits = _mm_setzero_si128();
    for (int d = 0; d < CapLayout::kDirections; ++d) {
      const int b = v - cap.offset[d];
      const __m512d dx = _mm512_sub_pd(ax, _mm512_loadu_pd(px + b));
      const __m512d dy = _mm512_sub_pd(ay, _mm512_loadu_pd(py + b));
      const __m512d dz = _mm512_sub_pd(az, _mm512_loadu_pd(pz + b));
      const __m512d length2 = _mm512_add_pd(
          _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
      const __m512d limit = _mm512_mask_loadu_pd(least[d], lanes, cap.limit_squared[d].data() + v);
      least[d] = _mm512_min_pd(least[d], limit);
      const __mmask8 close =
          _mm512_mask_cmp_pd_mask(lanes, length2, _mm512_mul_pd(near, limit), _CMP_GE_OQ);
      bits = _mm_or_si128(bits, _mm_maskz_set1_epi8(close, static_cast<char>(1 << d)));
    }
    _mm_storel_epi64(reinterpret_cast<__m128i*>(check + v), bits);
  }
  for (const __m512d& l : least) smallest = std::min(smallest, _mm512_reduce_min_pd(l));
#else
  for (int v = begin; v < n; ++v) {
    std::uint8_t bits = 0;
    for (int d = 0; d < CapLayout::kDirections; ++d) {
      const int offset = cap.offset[d];
      const double limit = cap.limit_squared[d][v];
      smallest = std::min(smallest, limit);
      const double dx = px[v] - px[v - offset];
      const double dy = py[v] - py[v - offset];
      const double dz = pz[v] - pz[v - offset];
      if (dx * dx + dy * dy + dz * dz >= kNear * limit) bits |= 1u << d;
    }
    check[v] = bits;
  }
#endif
  return smallest;
}

// The vertices among 64 from `check` with a bit set, as bits.
std::uint64_t nonzero(const std::uint8_t* check) {
#if defined(__AVX512BW__)
  const __m512i bytes = _mm512_loadu_si512(check);
  return _mm512_test_epi8_mask(bytes, bytes);
#else
  std::uint64_t bits = 0;
  for (int j = 0; j < 64; ++j) bits |= std::uint64_t{check[j] != 0} << j;
  return bits;
#endif
}

}  // namespace

CapLayout make_cap_layout(const Model& model, double max_ratio) {
  CapLayout cap;
  const int n = model.vertex_count();
  const int nw = model.nw;
  cap.offset = {1, nw, nw + 1, nw - 1, 2, 2 * nw};
  for (auto& limits : cap.limit_squared) {
    limits.assign(n, std::numeric_limits<double>::infinity());
  }
  cap.first_spring.assign(n + 1, 0);
  std::size_t k = 0;
  for (int v = 0; v < n; ++v) {
    cap.first_spring[v] = k;
    for (; k < model.springs.size() && model.springs[k].a == v; ++k) {
      const clothcmp::Spring& s = model.springs[k];
      for (int d = 0; d < CapLayout::kDirections; ++d) {
        if (s.b != v - cap.offset[d]) continue;
        const double max_length = max_ratio * s.rest_length;
        cap.limit_squared[d][v] = kSafelyInside * (max_length * max_length);
      }
    }
  }
  cap.first_spring[n] = k;
  return cap;
}

void limit_deformation(const Model& model, double max_ratio, State& state) {
  std::int64_t corrections = 0;
  for (const clothcmp::Spring& s : model.springs) {
    corrections += cap_spring(model, max_ratio, s, state.position);
  }
  state.counters.cap_corrections += corrections;
  if (corrections > 0) ++state.counters.cap_steps;
}

// The same result as the plain loop. A vectorised pass flags, from the positions the
// stage starts with, the springs near their limits (within 1 %) or over them; the others
// are visited only if their ends move. The springs are visited in creation order, but
// only the flagged ones. A correction moves its ends by at most its excess, which
// moved[] adds up per point. A spring that was more than 1 % below its limit can reach
// it only when its two ends together have moved at least 1 % of its safe length, so
// only when one of them has moved half of 1 % of the shortest safe length (`room`);
// from then on every later spring at that point is flagged. So every spring the plain
// loop would shorten is visited. Vertices without a flagged spring are skipped 64 at a
// time.
namespace {

// The directions have distinct offsets from nw = 4 on, and the model holds CS184's
// springs (each vertex's in direction order): the fast path applies; otherwise the plain
// loop.
bool cs184_grid(const Model& model, const CapLayout& cap) {
  const int n = model.vertex_count();
  const int nw = model.nw;
  const int nh = model.nh;
  const std::size_t cs184_springs =
      n == 0 ? 0
             : static_cast<std::size_t>(nw - 1) * nh + static_cast<std::size_t>(nw) * (nh - 1) +
                   2 * static_cast<std::size_t>(nw - 1) * (nh - 1) +
                   static_cast<std::size_t>(std::max(nw - 2, 0)) * nh +
                   static_cast<std::size_t>(nw) * std::max(nh - 2, 0);
  return nw >= 4 && nh >= 1 && model.springs.size() == cs184_springs &&
         cap.first_spring.size() == static_cast<std::size_t>(n) + 1;
}

// Sizes the scratch for n vertices on an nw x nh grid, once per grid.
void size_cap_scratch(CapScratch& scratch, int nw, int nh, int n) {
  if (scratch.nw == nw && scratch.nh == nh) return;
  const int words = (n + 63) / 64;
  scratch.nw = nw;
  scratch.nh = nh;
  scratch.front = (2 * nw + 15) / 8 * 8;
  scratch.position.assign(3 * static_cast<std::size_t>(scratch.front + n + 8), 0.0);
  scratch.check.assign(64 * static_cast<std::size_t>(words) + 8, 0);
  scratch.moved.assign(n, 0.0);
  scratch.moved_points.clear();
  scratch.springs.resize(n);
  for (int v = 0; v < n; ++v) {
    const int x = v % nw, y = v / nw;
    scratch.springs[v] = static_cast<std::uint8_t>(
        unsigned{x >= 1} | unsigned{y >= 1} << 1 | unsigned{x >= 1 && y >= 1} << 2 |
        unsigned{x + 1 < nw && y >= 1} << 3 | unsigned{x >= 2} << 4 | unsigned{y >= 2} << 5);
  }
}

}  // namespace

void limit_deformation(const Model& model, const Setup& setup, State& state) {
  const CapLayout& cap = setup.cap;
  const double ratio = setup.options.deformation_cap_ratio;
  const int n = model.vertex_count();
  const int nw = model.nw;
  const int nh = model.nh;
  if (!cs184_grid(model, cap)) {
    limit_deformation(model, ratio, state);
    return;
  }
  const int words = (n + 63) / 64;
  CapScratch& scratch = stage_scratch(state).cap;
  size_cap_scratch(scratch, nw, nh, n);
  const std::size_t stride = static_cast<std::size_t>(scratch.front + n + 8);
  double* px = scratch.position.data() + scratch.front;
  double* py = px + stride;
  double* pz = py + stride;
  std::vector<Vec3>& x = state.position;
  const double* packed = x.data()->data();
  for (int v = 0; v < n; ++v) {
    px[v] = packed[3 * v];
    py[v] = packed[3 * v + 1];
    pz[v] = packed[3 * v + 2];
  }
  std::uint8_t* check = scratch.check.data();
  const std::uint8_t* springs = scratch.springs.data();
  const double smallest_limit = flag_springs(cap, px, py, pz, 0, n, check);
  // Half of 1 % of the shortest safe length, less a margin for rounding.
  const double room = 0.5 * 0.01 * std::sqrt(smallest_limit) * (1.0 - 1e-6);
  double* moved = scratch.moved.data();

  // Flags the springs of vertices after `current` that have an end at `point` (branch
  // free; a bit where `later` has no spring in that direction is ignored).
  const auto flag_later = [&](int point, int current) {
    for (int d = 0; d < CapLayout::kDirections; ++d) {
      const int later = point + cap.offset[d];
      const bool inside = later > current && later < n;
      check[inside ? later : n] |= static_cast<std::uint8_t>(inside) << d;  // n: a spare 0
    }
  };
  // A correction of `excess` moved `point` by share x excess, to rounding (the last
  // term bounds the rounding of the position itself). True once it has moved `room`.
  const auto record_move = [&](int point, double share, double excess) {
    if (moved[point] == 0.0) scratch.moved_points.push_back(point);
    const Vec3& p = x[point];
    moved[point] += share * excess * (1.0 + 1e-9) +
                    1e-15 * (1.0 + std::fabs(p.x()) + std::fabs(p.y()) + std::fabs(p.z()));
    return moved[point] >= room;
  };
  std::int64_t corrections = 0;
  for (int w = 0; w < words; ++w) {
    std::uint64_t visit = nonzero(check + 64 * w);
    while (visit != 0) {
      const int j = std::countr_zero(visit);
      const int a = 64 * w + j;
      const unsigned own = springs[a];
      unsigned pending = check[a] & own;
      while (pending != 0) {
        const int d = std::countr_zero(pending);
        pending &= pending - 1;
        // Most checks end here: the partner's index and the limit need no spring.
        const double limit = cap.limit_squared[d][a];
        if ((x[a] - x[a - cap.offset[d]]).squaredNorm() < limit) continue;
        const clothcmp::Spring& s =
            model.springs[cap.first_spring[a] + std::popcount(own & ((1u << d) - 1))];
        double excess = 0.0;
        if (!cap_spring(model, ratio, limit, s, x, excess)) continue;
        ++corrections;
        const bool a_moves = !model.pinned[s.a], b_moves = !model.pinned[s.b];
        const double share = a_moves && b_moves ? 0.5 : 1.0;
        if (a_moves && record_move(s.a, share, excess)) {
          // Its own later springs, then those of the later vertices tied to it.
          pending |= own & (~0u << (d + 1));
          flag_later(s.a, a);
        }
        if (b_moves && record_move(s.b, share, excess)) flag_later(s.b, a);
      }
      // Vertices after j in this word, including those just flagged.
      visit = j == 63 ? 0 : nonzero(check + 64 * w) & (~std::uint64_t{0} << (j + 1));
    }
  }
  for (const int point : scratch.moved_points) moved[point] = 0.0;
  scratch.moved_points.clear();
  state.counters.cap_corrections += corrections;
  if (corrections > 0) ++state.counters.cap_steps;
}

}  // namespace mycloth
