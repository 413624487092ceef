// Stage 2 of symplectic_euler: semi-implicit Euler, the integrator of Bullet's explicit
// deformable path:
//   v_new = keep (v + a dt),   x_new = x + v_new dt,   a = F / m,
// with keep the damping law's velocity factor per step. Pinned points do not move.
#include <algorithm>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "mycloth/mycloth.h"
#include "mycloth/simd.h"

namespace mycloth {

void integrate_symplectic_euler(const Model& model, const Setup& setup, State& state) {
  const double keep = setup.velocity_keep;
  const double dt = setup.dt;
  const int n = static_cast<int>(state.position.size());
  double* __restrict x = state.position.data()->data();
  double* __restrict previous = state.previous_position.data()->data();
  double* __restrict predicted = state.predicted_position.data()->data();
  double* __restrict v = state.velocity.data()->data();
  const double* __restrict force = state.force.data()->data();
  const double* __restrict mass = model.mass.data();
#if defined(__AVX512F__)
  // 8 points (24 doubles) at a time, in packed order, each mass repeated per axis.
  const __m512d keep_v = _mm512_set1_pd(keep), dt_v = _mm512_set1_pd(dt);
  for (int i = 0; i < n; i += 8) {
    const int count = std::min(8, n - i);
    __m512d m[3];
    simd::triple(mass + i, count, m[0], m[1], m[2]);
    for (int part = 0; part < 3; ++part) {
      const std::ptrdiff_t t = 3 * static_cast<std::ptrdiff_t>(i) + 8 * part;
      const __mmask8 lanes = simd::lanes_below(3 * count, 8 * part);
      const __m512d now = _mm512_maskz_loadu_pd(lanes, x + t);
      const __m512d f = _mm512_maskz_loadu_pd(lanes, force + t);
      const __m512d velocity =
          _mm512_mul_pd(keep_v, _mm512_add_pd(_mm512_maskz_loadu_pd(lanes, v + t),
                                              _mm512_mul_pd(_mm512_div_pd(f, m[part]), dt_v)));
      const __m512d next = _mm512_add_pd(now, _mm512_mul_pd(velocity, dt_v));
      _mm512_mask_storeu_pd(v + t, lanes, velocity);
      _mm512_mask_storeu_pd(x + t, lanes, next);
      _mm512_mask_storeu_pd(previous + t, lanes, now);
      _mm512_mask_storeu_pd(predicted + t, lanes, next);
    }
  }
#else
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const int t = 3 * i + axis;
      const double now = x[t];
      v[t] = keep * (v[t] + force[t] / mass[i] * dt);
      x[t] = now + v[t] * dt;
      previous[t] = now;
      predicted[t] = x[t];
    }
  }
#endif
  hold_pins(model, state);
}

}  // namespace mycloth
