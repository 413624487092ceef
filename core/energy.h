#pragma once
// Energies as docs/metrics.md defines them: pure functions of a
// state, the same for every solver, so Bullet's numbers mean what ours mean.
#include <span>

#include "core/model.h"
#include "core/vec.h"

namespace clothcmp {

struct Energies {
  double kinetic = 0.0;        // J, sum 1/2 m |v|^2
  double gravitational = 0.0;  // J, sum -m g . x
  double elastic = 0.0;        // J, sum over enabled springs 1/2 k (|xa - xb| - L)^2
  double total() const { return kinetic + gravitational + elastic; }
};

double kinetic_energy(const Model& model, std::span<const Vec3> velocities);
double gravitational_energy(const Model& model, std::span<const Vec3> positions);
double elastic_energy(const Model& model, std::span<const Vec3> positions);
Energies energies(const Model& model, std::span<const Vec3> positions,
                  std::span<const Vec3> velocities);

// Simple per-frame figures of one state.
struct StateFigures {
  double min_height = 0.0;       // m, min y over vertices
  double max_strain = 0.0;       // max_strain(strain_figures()) of core/metrics.h: the largest
                                 // |xa - xb| / L - 1 over springs that carry force
  double max_penetration = 0.0;  // m, deepest vertex inside any collider, 0 if none
};
StateFigures state_figures(const Model& model, std::span<const Vec3> positions);

// Depth of x inside a collider (positive = inside); for a plane, minus the signed distance.
double sphere_penetration(const SphereDef& sphere, const Vec3& x);
double plane_penetration(const PlaneDef& plane, const Vec3& x);

}  // namespace clothcmp
