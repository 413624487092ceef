// Stage 4: collisions with every collider, as the seed write-up describes. A point that
// collides is moved to a target on the surface, scaled back towards its previous
// position by the friction:  x = x_prev + keep (target - x_prev), keep = 1 - friction
// under CS184's per-step law (Setup holds each collider's keep for the run's law). A plane
// acts on a crossing (CS184), or also on a point resting within its surface offset
// (Options::plane_contact).
#include <algorithm>
#include <cmath>

#include "mycloth/mycloth.h"
#include "mycloth/simd.h"

namespace mycloth {
namespace {

#if !defined(__AVX512F__)
// Inside the sphere: target is the surface point in the direction of x from the centre.
void collide_sphere(const clothcmp::SphereDef& sphere, double keep, const Vec3& previous, Vec3& x) {
  const Vec3 offset = x - sphere.origin;
  const double distance2 = offset.squaredNorm();
  if (distance2 >= sphere.radius * sphere.radius) return;
  const Vec3 target = sphere.origin + sphere.radius * (offset / std::sqrt(distance2));
  x = previous + keep * (target - previous);
}
#endif

// Crossed the plane this step (x and x_prev on opposite sides), or with `resting` ended
// within the surface offset of it on the side it came from: target is x projected on the
// plane, moved back by the surface offset to that side.
void collide_plane(const clothcmp::PlaneDef& plane, double keep, bool resting, const Vec3& previous,
                   Vec3& x) {
  const double now = plane.normal.dot(x - plane.point);
  const double before = plane.normal.dot(previous - plane.point);
  const double side = before < 0.0 ? -1.0 : 1.0;
  const bool crossed = (now < 0.0) != (before < 0.0);
  if (!crossed && !(resting && side * now < kPlaneSurfaceOffset)) return;
  const Vec3 target = x - (now - side * kPlaneSurfaceOffset) * plane.normal;
  x = previous + keep * (target - previous);
}

#if defined(__AVX512F__)
// collide_sphere on 8 points at a time: each lane computes the scalar expression in the
// same order (offset, squared norm x*x + y*y + z*z, o + r (offset / |offset|), then
// previous + keep (target - previous)), so the result is the same bit for bit.
void collide_sphere_lanes(const Model& model, const clothcmp::SphereDef& sphere, double keep,
                          State& state) {
  const int n = static_cast<int>(state.position.size());
  double* x = state.position.data()->data();
  const double* previous = state.previous_position.data()->data();
  const __m512d keep8 = _mm512_set1_pd(keep);
  const __m512d r = _mm512_set1_pd(sphere.radius);
  const __m512d r2 = _mm512_set1_pd(sphere.radius * sphere.radius);
  const __m512d o[3] = {_mm512_set1_pd(sphere.origin.x()), _mm512_set1_pd(sphere.origin.y()),
                        _mm512_set1_pd(sphere.origin.z())};
  for (int i = 0; i < n; i += 8) {
    const int count = std::min(8, n - i);
    __m512d p[3];
    simd::load_points(x + 3 * i, count, p[0], p[1], p[2]);
    __m512d offset[3];
    for (int a = 0; a < 3; ++a) offset[a] = _mm512_sub_pd(p[a], o[a]);
    const __m512d d2 = _mm512_add_pd(
        _mm512_add_pd(_mm512_mul_pd(offset[0], offset[0]), _mm512_mul_pd(offset[1], offset[1])),
        _mm512_mul_pd(offset[2], offset[2]));
    __mmask8 inside =
        _mm512_cmp_pd_mask(d2, r2, _CMP_LT_OQ) & static_cast<__mmask8>((1u << count) - 1);
    if (!inside) continue;
    for (int l = 0; l < count; ++l) {
      if (model.pinned[i + l]) inside &= static_cast<__mmask8>(~(1u << l));
    }
    if (!inside) continue;
    __m512d q[3];
    simd::load_points(previous + 3 * i, count, q[0], q[1], q[2]);
    const __m512d length = _mm512_sqrt_pd(d2);
    for (int a = 0; a < 3; ++a) {
      const __m512d target =
          _mm512_add_pd(o[a], _mm512_mul_pd(r, _mm512_div_pd(offset[a], length)));
      p[a] = _mm512_mask_mov_pd(
          p[a], inside, _mm512_add_pd(q[a], _mm512_mul_pd(keep8, _mm512_sub_pd(target, q[a]))));
    }
    simd::store_points(x + 3 * i, count, p[0], p[1], p[2]);
  }
}
#endif

}  // namespace

// Points do not interact here, so looping collider by collider gives each point the
// same sequence as CS184's point-by-point loop (spheres, then planes).
void collide(const Model& model, const Setup& setup, State& state) {
  const std::size_t n = state.position.size();
  for (std::size_t c = 0; c < model.spheres.size(); ++c) {
    const double keep = setup.sphere_keep[c];
#if defined(__AVX512F__)
    collide_sphere_lanes(model, model.spheres[c], keep, state);
#else
    for (std::size_t i = 0; i < n; ++i) {
      if (!model.pinned[i]) {
        collide_sphere(model.spheres[c], keep, state.previous_position[i], state.position[i]);
      }
    }
#endif
  }
  const bool resting = setup.options.plane_contact == PlaneContact::resting;
  for (std::size_t c = 0; c < model.planes.size(); ++c) {
    const double keep = setup.plane_keep[c];
    for (std::size_t i = 0; i < n; ++i) {
      if (!model.pinned[i]) {
        collide_plane(model.planes[c], keep, resting, state.previous_position[i],
                      state.position[i]);
      }
    }
  }
}

}  // namespace mycloth
