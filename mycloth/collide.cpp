// Stage 4: collisions with every collider, as the seed write-up describes. A point that
// collides is moved to a target on the surface, scaled back towards its previous
// position by the friction:  x = x_prev + keep (target - x_prev), keep = 1 - friction
// under CS184's per-step law (Setup holds each collider's keep for the run's law).
#include <cmath>

#include "mycloth/mycloth.h"

namespace mycloth {
namespace {

// CS184's SURFACE_OFFSET: a plane target sits this far on the side the point came from.
constexpr double kSurfaceOffset = 0.0001;  // m

// Inside the sphere: target is the surface point in the direction of x from the centre.
void collide_sphere(const clothcmp::SphereDef& sphere, double keep, const Vec3& previous,
                    Vec3& x) {
  const Vec3 offset = x - sphere.origin;
  const double distance2 = offset.squaredNorm();
  if (distance2 >= sphere.radius * sphere.radius) return;
  const Vec3 target = sphere.origin + sphere.radius * (offset / std::sqrt(distance2));
  x = previous + keep * (target - previous);
}

// Crossed the plane this step (x and x_prev on opposite sides): target is x projected on
// the plane, moved back by the surface offset to the side it came from.
void collide_plane(const clothcmp::PlaneDef& plane, double keep, const Vec3& previous,
                   Vec3& x) {
  const double now = plane.normal.dot(x - plane.point);
  const double before = plane.normal.dot(previous - plane.point);
  if ((now < 0.0) == (before < 0.0)) return;
  const double side = before < 0.0 ? -1.0 : 1.0;
  const Vec3 target = x - (now - side * kSurfaceOffset) * plane.normal;
  x = previous + keep * (target - previous);
}

}  // namespace

// Points do not interact here, so looping collider by collider gives each point the
// same sequence as CS184's point-by-point loop (spheres, then planes).
void collide(const Model& model, const Setup& setup, State& state) {
  const std::size_t n = state.position.size();
  for (std::size_t c = 0; c < model.spheres.size(); ++c) {
    const double keep = setup.sphere_keep[c];
    for (std::size_t i = 0; i < n; ++i) {
      if (!model.pinned[i]) {
        collide_sphere(model.spheres[c], keep, state.previous_position[i], state.position[i]);
      }
    }
  }
  for (std::size_t c = 0; c < model.planes.size(); ++c) {
    const double keep = setup.plane_keep[c];
    for (std::size_t i = 0; i < n; ++i) {
      if (!model.pinned[i]) {
        collide_plane(model.planes[c], keep, state.previous_position[i], state.position[i]);
      }
    }
  }
}

}  // namespace mycloth
