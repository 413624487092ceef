// Stage 5: deformation limit (Provot 1995, "Deformation constraints in a mass-spring
// model to describe rigid cloth behavior"). A spring longer than max_ratio x rest is
// shortened to that length: each end moves half the excess, or the free end all of it
// when the other is pinned. Springs are visited in CS184's creation order, every kind
// whether or not its force is enabled, each correction seeing the previous ones.
#include <algorithm>
#include <cmath>
#include <limits>

#include "mycloth/mycloth.h"

namespace mycloth {
namespace {

// Squared lengths below the squared limit by more than rounding cannot be over the
// limit; CS184's own test |d| > max decides the rest.
constexpr double kSafelyInside = 1.0 - 1e-12;

// CS184's cap over springs [first, last) of the model, in order.
void cap_springs(const Model& model, double max_ratio, std::size_t first, std::size_t last,
                 std::vector<Vec3>& x) {
  for (std::size_t k = first; k < last; ++k) {
    const clothcmp::Spring& s = model.springs[k];
    const Vec3 d = x[s.a] - x[s.b];
    const double max_length = max_ratio * s.rest_length;
    const double length2 = d.squaredNorm();
    if (length2 < kSafelyInside * (max_length * max_length)) continue;
    const double length = std::sqrt(length2);
    if (!(length > max_length)) continue;
    const bool a_pinned = model.pinned[s.a], b_pinned = model.pinned[s.b];
    if (a_pinned && b_pinned) continue;
    const Vec3 correction = (length - max_length) * (d / length);
    if (a_pinned) {
      x[s.b] += correction;
    } else if (b_pinned) {
      x[s.a] -= correction;
    } else {
      x[s.a] -= 0.5 * correction;
      x[s.b] += 0.5 * correction;
    }
  }
}

// True when any spring of vertices [v, v + count) may be over its limit. Reads partners
// up to 2 rows back, so v must be at least 2 nw.
bool block_may_exceed(const CapLayout& cap, const double* __restrict x, int v, int count) {
  std::int64_t flagged = 0;
  for (int d = 0; d < CapLayout::kDirections; ++d) {
    const double* __restrict a = x + 3 * v;
    const double* __restrict b = x + 3 * (v - cap.offset[d]);
    const double* __restrict limit = cap.limit_squared[d].data() + v;
    for (int j = 0; j < count; ++j) {
      const double dx = a[3 * j] - b[3 * j];
      const double dy = a[3 * j + 1] - b[3 * j + 1];
      const double dz = a[3 * j + 2] - b[3 * j + 2];
      flagged |= static_cast<std::int64_t>(dx * dx + dy * dy + dz * dz >= limit[j]);
    }
  }
  return flagged != 0;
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
  cap_springs(model, max_ratio, 0, model.springs.size(), state.position);
}

// The same result as limit_deformation: blocks of vertices whose springs are all safely
// within their limits, given the positions left by the blocks before, are skipped; the
// others run CS184's loop over their springs.
void limit_deformation(const Model& model, const Setup& setup, State& state) {
  const CapLayout& cap = setup.cap;
  const double ratio = setup.options.deformation_cap_ratio;
  const int n = model.vertex_count();
  const int first_blocked = std::min(2 * model.nw, n);
  cap_springs(model, ratio, 0, cap.first_spring[first_blocked], state.position);
  const double* x = state.position.data()->data();
  for (int v = first_blocked; v < n; v += CapLayout::kBlock) {
    const int count = std::min(CapLayout::kBlock, n - v);
    if (!block_may_exceed(cap, x, v, count)) continue;
    cap_springs(model, ratio, cap.first_spring[v], cap.first_spring[v + count], state.position);
  }
}

}  // namespace mycloth
