#include "core/energy.h"

#include <algorithm>
#include <cmath>

#include "core/metrics.h"

namespace clothcmp {

double kinetic_energy(const Model& model, std::span<const Vec3> velocities) {
  double sum = 0.0;
  for (std::size_t i = 0; i < velocities.size(); ++i) {
    sum += 0.5 * model.mass[i] * velocities[i].squaredNorm();
  }
  return sum;
}

double gravitational_energy(const Model& model, std::span<const Vec3> positions) {
  double sum = 0.0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    sum -= model.mass[i] * model.gravity.dot(positions[i]);
  }
  return sum;
}

double elastic_energy(const Model& model, std::span<const Vec3> positions) {
  double sum = 0.0;
  for (const Spring& s : model.springs) {
    const double k = model.stiffness(s);
    if (k == 0.0) continue;
    const double stretch = (positions[s.a] - positions[s.b]).norm() - s.rest_length;
    sum += 0.5 * k * stretch * stretch;
  }
  return sum;
}

Energies energies(const Model& model, std::span<const Vec3> positions,
                  std::span<const Vec3> velocities) {
  return {kinetic_energy(model, velocities), gravitational_energy(model, positions),
          elastic_energy(model, positions)};
}

double sphere_penetration(const SphereDef& sphere, const Vec3& x) {
  return sphere.radius - (x - sphere.origin).norm();
}

double plane_penetration(const PlaneDef& plane, const Vec3& x) {
  return -plane.normal.dot(x - plane.point);
}

StateFigures state_figures(const Model& model, std::span<const Vec3> positions) {
  StateFigures figures;
  figures.min_height = positions.empty() ? 0.0 : positions[0].y();
  for (const Vec3& x : positions) {
    figures.min_height = std::min(figures.min_height, x.y());
    for (const SphereDef& sphere : model.spheres) {
      figures.max_penetration = std::max(figures.max_penetration, sphere_penetration(sphere, x));
    }
    for (const PlaneDef& plane : model.planes) {
      figures.max_penetration = std::max(figures.max_penetration, plane_penetration(plane, x));
    }
  }
  figures.max_strain = max_strain(strain_figures(model, positions));
  return figures;
}

}  // namespace clothcmp
