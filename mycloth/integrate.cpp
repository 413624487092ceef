// Stage 2 of verlet: Verlet with CS184's damping,
//   x_new = x + keep (x - x_prev) + a dt^2,   a = F / m,
// where keep is the damping law's velocity factor per step (1 - d/100 for CS184's).
// Pinned points do not move. Also the velocity bookkeeping every integrator shares.
#include <algorithm>
#include <cstdint>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "mycloth/mycloth.h"
#include "mycloth/simd.h"

namespace mycloth {

void integrate_verlet(const Model& model, const Setup& setup, State& state) {
  const double keep = setup.velocity_keep;
  const double dt2 = setup.dt * setup.dt;
  const int n = static_cast<int>(state.position.size());
  double* __restrict x = state.position.data()->data();
  double* __restrict previous = state.previous_position.data()->data();
  const double* __restrict force = state.force.data()->data();
  const double* __restrict mass = model.mass.data();
  // Every point is stepped branch-free so the loop vectorises; pinned points are put
  // back afterwards (no stage ever moves them, so they sit at their initial position).
#if defined(__AVX512F__)
  // 8 points (24 doubles) at a time, in packed order, each mass repeated per axis.
  const __m512d keep_v = _mm512_set1_pd(keep), dt2_v = _mm512_set1_pd(dt2);
  for (int i = 0; i < n; i += 8) {
    const int count = std::min(8, n - i);
    __m512d m[3];
    simd::triple(mass + i, count, m[0], m[1], m[2]);
    for (int part = 0; part < 3; ++part) {
      const std::ptrdiff_t t = 3 * static_cast<std::ptrdiff_t>(i) + 8 * part;
      const __mmask8 lanes = simd::lanes_below(3 * count, 8 * part);
      const __m512d now = _mm512_maskz_loadu_pd(lanes, x + t);
      const __m512d before = _mm512_maskz_loadu_pd(lanes, previous + t);
      const __m512d f = _mm512_maskz_loadu_pd(lanes, force + t);
      const __m512d next =
          _mm512_add_pd(_mm512_add_pd(now, _mm512_mul_pd(keep_v, _mm512_sub_pd(now, before))),
                        _mm512_mul_pd(_mm512_div_pd(f, m[part]), dt2_v));
      _mm512_mask_storeu_pd(x + t, lanes, next);
      _mm512_mask_storeu_pd(previous + t, lanes, now);
    }
  }
#else
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const int t = 3 * i + axis;
      const double now = x[t];
      x[t] = now + keep * (now - previous[t]) + force[t] / mass[i] * dt2;
      previous[t] = now;
    }
  }
#endif
  hold_pins(model, state);
}

void hold_pins(const Model& model, State& state) {
  const bool velocity_state = !state.velocity.empty();  // verlet has none
  for (const int i : model.pinned_indices) {
    state.position[i] = model.initial_positions[i];
    state.previous_position[i] = model.initial_positions[i];
    if (velocity_state) {
      state.predicted_position[i] = model.initial_positions[i];
      state.velocity[i] = Vec3::Zero();
    }
  }
}

void update_velocities(const Model& model, const Setup& setup, State& state) {
  (void)model;
  const double inverse_dt = 1.0 / setup.dt;
  const std::size_t n = state.position.size();
  const bool every_vertex = setup.options.integrator == Integrator::xpbd;
  std::size_t first = 0;
#if defined(__AVX512F__)
  // 8 points (24 doubles) at a time: a point moved when any of its 3 doubles differs
  // from the prediction (as Vec3 !=); its 3 velocities are then (x - x_prev) / dt.
  if (!every_vertex) {
    const double* x = state.position.data()->data();
    const double* predicted = state.predicted_position.data()->data();
    const double* previous = state.previous_position.data()->data();
    double* v = state.velocity.data()->data();
    const __m512d inverse = _mm512_set1_pd(inverse_dt);
    for (; first + 8 <= n; first += 8) {
      std::uint32_t differs = 0;  // bit per double
      for (int part = 0; part < 3; ++part) {
        const std::size_t t = 3 * first + 8 * part;
        differs |= std::uint32_t{_mm512_cmp_pd_mask(_mm512_loadu_pd(x + t),
                                                    _mm512_loadu_pd(predicted + t), _CMP_NEQ_UQ)}
                   << (8 * part);
      }
      if (differs == 0) continue;
      // Bit 3j: point j moved; then spread to its 3 doubles.
      const std::uint32_t point = (differs | differs >> 1 | differs >> 2) & 0x249249u;
      const std::uint32_t lanes = point | point << 1 | point << 2;
      for (int part = 0; part < 3; ++part) {
        const std::size_t t = 3 * first + 8 * part;
        const __m512d velocity = _mm512_mul_pd(
            _mm512_sub_pd(_mm512_loadu_pd(x + t), _mm512_loadu_pd(previous + t)), inverse);
        _mm512_mask_storeu_pd(v + t, static_cast<__mmask8>(lanes >> (8 * part)), velocity);
      }
    }
  }
#endif
  for (std::size_t i = first; i < n; ++i) {
    if (every_vertex || state.position[i] != state.predicted_position[i]) {
      state.velocity[i] = (state.position[i] - state.previous_position[i]) * inverse_dt;
    }
  }
}

void velocities(const Setup& setup, const State& state, std::span<Vec3> out) {
  if (!state.velocity.empty()) {
    std::copy(state.velocity.begin(), state.velocity.end(), out.begin());
    return;
  }
  const double inverse_dt = 1.0 / setup.dt;
  for (std::size_t i = 0; i < state.position.size(); ++i) {
    out[i] = (state.position[i] - state.previous_position[i]) * inverse_dt;
  }
}

}  // namespace mycloth
