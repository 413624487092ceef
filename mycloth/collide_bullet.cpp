// Stage 4 with contact_rule = bullet_deformable: the node contacts of Bullet 3.24's
// deformable world (btDeformableMultiBodyDynamicsWorld, explicit, SDF_RD node contacts
// against static rigid bodies, split impulse on, the link damping 0 as bullet_ref maps
// it), so that --matched can hold mycloth to Bullet's contact rule instead of CS184's.
// It runs after symplectic Euler, which left v* = keep (v + a dt) in the velocity and the
// prediction q = x + v* dt in the position. Per free vertex and collider, in CS184's
// order (spheres, then planes):
//   contact when q is inside the surface (Bullet: the shape shrunk by the margin, so the
//   margin band ends on our surface); gap g = signed distance of x, normal n at x;
//   split (position only) s += n min(erp (-g) / dt, max_push) when g <= 0;
//   b = max(g, 0) / dt, d = v.n + b; when d <= 0 (binding): D = -d, v_t = v - (v.n) n,
//     sliding (mu D < |v_t|): v += D n - mu D v_t / |v_t|, else sticking: v = -b n;
// then a binding vertex ends at x + (v + s) dt with velocity v, and a vertex whose
// contacts all separate ends at q with velocity v* - s (Bullet's split push, left out of
// its unconstrained solve, is taken from the velocity). A sphere's distance and normal
// come, as in Bullet, from a sparse signed distance field (Options::contact_sdf_voxel; 0:
// the exact sphere); a plane's are exact, as Bullet's field is on a box face. A vertex
// touching two colliders is solved once per collider in order (Bullet iterates
// Gauss-Seidel, up to 10 passes).
#include <algorithm>
#include <cfloat>
#include <cmath>

#include "mycloth/mycloth.h"

namespace mycloth {
namespace {

// Beyond the rounding of either distance: a prediction this far outside the exact sphere
// is outside the field's (m).
constexpr double kOutsideTolerance = 1e-9;
// Bullet's btContactSolverInfo defaults for deformable contacts.
constexpr double kErrorReduction = 0.06;  // m_deformable_erp
constexpr double kMaxPushVelocity = 0.1;  // m/s, m_deformable_maxErrorReduction

struct NodeContact {
  Vec3 velocity = Vec3::Zero();  // m/s, v* then corrected by each binding contact
  Vec3 split = Vec3::Zero();     // m/s, position-only push
  bool touched = false;          // some contact was found
  bool binding = false;          // some contact corrected the velocity
};

// One contact with gap `gap` (m, signed, at x) along the unit normal `normal`.
void resolve(double gap, const Vec3& normal, double friction, double dt, NodeContact& node) {
  node.touched = true;
  if (gap <= 0.0) {
    node.split += normal * std::min(kErrorReduction * (-gap) / dt, kMaxPushVelocity);
  }
  const double allowance = std::max(gap, 0.0) / dt;
  const double normal_speed = node.velocity.dot(normal);
  const double approach = normal_speed + allowance;
  if (approach > 0.0) return;
  node.binding = true;
  const double push = -approach;
  const Vec3 tangential = node.velocity - normal_speed * normal;
  const double slip = tangential.norm();
  if (friction * push < slip) {
    node.velocity += push * normal - (friction * push / slip) * tangential;
  } else {
    node.velocity = -allowance * normal;
  }
}

struct Distance {
  double value = 0.0;  // m, signed, outside positive
  Vec3 normal = Vec3::UnitX();
};

// btSparseSdf<3>::Evaluate of Bullet 3.24 (btSparseSDF.h) for a sphere centred at the
// origin: the lattice voxel Z^3 of the shape's frame in cells of 3 voxels, each lattice
// point holding |p| - shape_radius (GJK's exact distance to a sphere), interpolated
// trilinearly at `p`; the normal is the gradient of the interpolant, normalised. The
// arithmetic follows Bullet's order, so the values agree to rounding.
Distance sparse_sdf_sphere(const Vec3& p, double voxel, double shape_radius) {
  constexpr int kCell = 3;
  int voxel_index[3];
  double fraction[3];
  double cell_origin[3];
  for (int axis = 0; axis < 3; ++axis) {
    double x = p[axis] / voxel / kCell;
    const int shift = x < 0 ? static_cast<int>(-x + 1) : 0;
    x += shift;
    const int cell = static_cast<int>(x);
    const double k = (x - cell) * kCell;
    voxel_index[axis] = static_cast<int>(k);
    fraction[axis] = k - voxel_index[axis];
    cell_origin[axis] = static_cast<double>(cell - shift) * kCell * voxel;
  }
  // Corners in Bullet's order: (000) (100) (110) (010) (001) (101) (111) (011).
  constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                 {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  double d[8];
  for (int c = 0; c < 8; ++c) {
    Vec3 corner;
    for (int axis = 0; axis < 3; ++axis) {
      corner[axis] = voxel * (voxel_index[axis] + kCorner[c][axis]) + cell_origin[axis];
    }
    d[c] = corner.norm() - shape_radius;
  }
  const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double fx = fraction[0], fy = fraction[1], fz = fraction[2];
  const double gx[] = {d[1] - d[0], d[2] - d[3], d[5] - d[4], d[6] - d[7]};
  const double gy[] = {d[3] - d[0], d[2] - d[1], d[7] - d[4], d[6] - d[5]};
  const double gz[] = {d[4] - d[0], d[5] - d[1], d[7] - d[3], d[6] - d[2]};
  Distance out;
  const Vec3 gradient(lerp(lerp(gx[0], gx[1], fy), lerp(gx[2], gx[3], fy), fz),
                      lerp(lerp(gy[0], gy[1], fx), lerp(gy[2], gy[3], fx), fz),
                      lerp(lerp(gz[0], gz[1], fx), lerp(gz[2], gz[3], fx), fy));
  const double length2 = gradient.squaredNorm();
  constexpr double kEpsilon2 = DBL_EPSILON * DBL_EPSILON;  // Bullet's safeNormalize
  out.normal = length2 >= kEpsilon2 ? Vec3(gradient / std::sqrt(length2)) : Vec3::UnitX();
  const double d0 = lerp(lerp(d[0], d[1], fx), lerp(d[3], d[2], fx), fy);
  const double d1 = lerp(lerp(d[4], d[5], fx), lerp(d[7], d[6], fx), fy);
  out.value = lerp(d0, d1, fz);
  return out;
}

// Distance of `x` from the sphere's surface as the run measures it.
Distance sphere_distance(const clothcmp::SphereDef& sphere, const Options& options, const Vec3& x) {
  const Vec3 offset = x - sphere.origin;
  if (options.contact_sdf_voxel > 0.0) {
    // Bullet's shape is the sphere shrunk by the margin, its contact band the margin.
    const double margin = options.contact_margin;
    Distance d = sparse_sdf_sphere(offset, options.contact_sdf_voxel, sphere.radius - margin);
    d.value -= margin;
    return d;
  }
  Distance d;
  const double length = offset.norm();
  d.value = length - sphere.radius;
  if (length > 0.0) d.normal = offset / length;
  return d;
}

}  // namespace

void collide_bullet_deformable(const Model& model, const Setup& setup, State& state) {
  const double dt = setup.dt;
  const std::size_t n = state.position.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (model.pinned[i]) continue;
    const Vec3& x = state.previous_position[i];
    const Vec3& predicted = state.position[i];
    NodeContact node;
    node.velocity = state.velocity[i];
    for (const clothcmp::SphereDef& sphere : model.spheres) {
      // The field interpolates a convex distance, so it never reads less than the exact
      // one (Jensen): a prediction clearly outside the exact sphere is outside the field
      // too, and most vertices need no lattice.
      const double reach = sphere.radius + kOutsideTolerance;
      if ((predicted - sphere.origin).squaredNorm() > reach * reach) continue;
      if (!(sphere_distance(sphere, setup.options, predicted).value < 0.0)) continue;
      const Distance at_x = sphere_distance(sphere, setup.options, x);
      resolve(at_x.value, at_x.normal, sphere.friction, dt, node);
    }
    for (const clothcmp::PlaneDef& plane : model.planes) {
      if (!(plane.normal.dot(predicted - plane.point) < 0.0)) continue;
      resolve(plane.normal.dot(x - plane.point), plane.normal, plane.friction, dt, node);
    }
    if (!node.touched) continue;
    if (node.binding) {
      state.velocity[i] = node.velocity;
      state.position[i] = x + (node.velocity + node.split) * dt;
    } else {
      state.velocity[i] = node.velocity - node.split;
    }
    state.predicted_position[i] = state.position[i];
  }
}

}  // namespace mycloth
