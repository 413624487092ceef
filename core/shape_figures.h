#pragma once
// Figures of a cloth's shape that do not care how it is folded (centre-of-mass height,
// contact area per collider, drape coefficient), and the phases of a run read from its
// kinetic-energy series. Pure functions of states of one Model, like core/metrics.h; a
// positions span of the wrong size is a programmer's mistake shown as std::invalid_argument.
//
// "Up" is minus the Model's gravity (y for the project's default gravity, and y when
// gravity is zero); the floor is the plane perpendicular to it.
#include <cstdint>
#include <span>
#include <vector>

#include "core/model.h"
#include "core/vec.h"

namespace clothcmp {

// Unit vector opposite to gravity; +y when gravity is zero.
Vec3 up_direction(const Model& model);

// Two unit vectors spanning the floor (perpendicular to up_direction): (x, z) exactly
// when gravity is along y, otherwise Eigen's unitOrthogonal() and up x u.
struct FloorAxes {
  Vec3 u = Vec3::UnitX();
  Vec3 v = Vec3::UnitZ();
};
FloorAxes floor_axes(const Model& model);

// Height of the mass-weighted centre (core/metrics.h's centre_of_mass) along
// up_direction, m: its y for the default gravity.
double centre_of_mass_height(const Model& model, std::span<const Vec3> positions);

// --- Areas of the rest mesh ---------------------------------------------------------

// Area of the cloth at rest, m^2: the sum of the Model's triangles in its initial
// positions (the positions the rest lengths were measured in, so the same as Heron's
// formula on the springs' rest lengths). width * height for a horizontal cloth.
double cloth_rest_area(const Model& model);

// Per vertex, one third of the rest area of every incident triangle, m^2 (lumped, as a
// mass matrix is lumped); sums to cloth_rest_area().
std::vector<double> vertex_rest_areas(const Model& model);

// --- Contact area per collider ------------------------------------------------------

enum class ColliderKind : std::uint8_t { sphere, plane };
const char* collider_kind_name(ColliderKind kind);

struct ColliderContact {
  ColliderKind kind = ColliderKind::sphere;
  int index = 0;          // into Model::spheres or Model::planes
  double area = 0.0;      // m^2, rest area of the vertices in contact
  double fraction = 0.0;  // area / cloth_rest_area, in [0, 1]
  int vertices = 0;       // vertices in contact
};

struct ContactAreas {
  std::vector<ColliderContact> colliders;  // every sphere, then every plane, Model order
  double any_area = 0.0;                   // m^2, vertices in contact with at least one collider
  double cloth_area = 0.0;                 // m^2, cloth_rest_area()
};

// Default contact distance: the Model's cloth thickness (CS184's 9.5 mm unless the scene
// sets it), or 5 mm when it is not positive. It is above what separates a resting vertex
// from the surface in either solver (mycloth puts it on the surface, 0.1 mm off a plane;
// Bullet keeps nodes its 5 mm margin off each shape and bullet_ref shrinks the colliders
// by that margin to compensate) and under half the 20 mm grid spacing of a 50x50 1 m
// cloth. Any proximity threshold also counts cloth just leaving the surface: on a sphere
// of radius r, tangent cloth stays within d for sqrt(2 r d) past the contact line (62 mm
// for r = 0.2 m), so compare runs at the same d.
double default_contact_distance(const Model& model);

// A vertex is in contact with a collider when its signed distance to the collider's
// surface (minus sphere_penetration / plane_penetration of core/energy.h) is at most
// `contact_distance` (m, >= 0); a vertex inside counts. Its vertex_rest_areas() entry is
// the area it contributes. A non-finite vertex is in contact with nothing.
ContactAreas contact_areas(const Model& model, std::span<const Vec3> positions,
                           double contact_distance);
ContactAreas contact_areas(const Model& model, std::span<const Vec3> positions);

// --- Shadow on the floor and drape coefficient --------------------------------------

struct ShadowOptions {
  // Sampling cell, m. 0: a quarter of the mean rest spacing sqrt(2 * cloth_rest_area /
  // triangles) (the grid spacing for square grid cells): 5.1 mm for a 50x50 1 m cloth.
  double cell_size = 0.0;
  // Cap on the grid (1 byte per cell); a larger floor extent (e.g. an exploding run) gets
  // coarser cells instead of more memory.
  std::int64_t max_cells = std::int64_t{1} << 22;
};

// The cloth's shadow on the floor: the UNION of its triangles projected along up, so
// layers of a fold count once. Sampled on a grid of square cells of side h over the
// projected bounding box: a cell counts when its centre lies in some triangle (closed
// triangles, and an edge shared by two triangles is evaluated identically for both, so no
// sample falls through a seam; triangles seen edge-on cast nothing). Only cells the
// shadow's outline crosses can be wrong, so the error is at most their area:
// <= 4 h (P + h * pieces) for an outline of length P in `pieces` connected pieces. Along
// a straight or smooth outline the errors mostly cancel; measured at the default cell on
// a 50x50 1 m cloth: axis-aligned, exact (the bound for an axis-aligned W x H rectangle
// is h (W + H) / 2 + h^2 / 4); turned in the floor plane, worst 0.13 % and rms 0.016 %
// over 90 angles; draped over a sphere of radius 0.2 m, 0.07 % below a 64x finer grid.
// Cost, linear in the rows the triangles span: 0.13-0.18 ms for that drape, 0.25 ms flat,
// 0.45 ms crumpled (4802 triangles, one thread CPU time on a loaded machine).
struct ShadowGrid {
  double cell_size = 0.0;  // m, after the max_cells cap; NaN for a non-finite state
  double min_u = 0.0;      // m, floor coordinates (FloorAxes) of the grid's corner
  double min_v = 0.0;
  int cells_u = 0;
  int cells_v = 0;
  std::vector<std::uint8_t> covered;  // cells_u * cells_v, index iu + cells_u * iv; 1 = shadow
  std::int64_t covered_count() const;
  double area() const;  // m^2, covered cells times cell area; NaN for a non-finite state
};
ShadowGrid shadow_grid(const Model& model, std::span<const Vec3> positions,
                       const ShadowOptions& options = {});
double shadow_area(const Model& model, std::span<const Vec3> positions,
                   const ShadowOptions& options = {});

// Drape coefficient of textile testing (Cusick's drape test, BS EN ISO 9073-9):
// DC = (A_shadow - A_support) / (A_cloth - A_support). A_support is pi r^2 of the Model's
// first sphere, or 0 without a sphere (DC is then the shadow's fraction of the cloth
// area: 1 flat, 0.5 folded in half, 0 hanging straight down). NaN when A_cloth <=
// A_support (a support as large as the cloth) or the state is not finite.
struct DrapeFigures {
  double coefficient = 0.0;   // DC, 1 for a flat cloth, lower the more it drapes
  double shadow_area = 0.0;   // m^2
  double support_area = 0.0;  // m^2
  double cloth_area = 0.0;    // m^2
  double cell_size = 0.0;     // m, the shadow's sampling cell
};
DrapeFigures drape_figures(const Model& model, std::span<const Vec3> positions,
                           const ShadowOptions& options = {});

// --- Phases of a run ----------------------------------------------------------------

// Frames [begin, end).
struct FrameRange {
  int begin = 0;
  int end = 0;
  bool empty() const { return end <= begin; }
  int size() const { return empty() ? 0 : end - begin; }
};

struct PhaseOptions {
  // The impact is over once the kinetic energy has fallen to this fraction of its peak
  // (90 % of it gone) if it has not rebounded before.
  double impact_fraction = 0.1;
  // A rebound: K rising more than this fraction of the peak above its lowest value since
  // the drop began. Smaller wiggles do not end the impact (Bullet's deformable drape on a
  // sphere pauses halfway down its drop with 1 % wiggles that mycloth's and Bullet
  // classic's runs do not have; at 2 % all three read the same drop).
  double rebound_fraction = 0.02;
  // At rest: kinetic energy at most this fraction of the peak (rms speed 3 % of the peak's).
  double rest_fraction = 1e-3;
};

// fall, impact, settling and rest follow one another and cover the finite frames:
// fall.begin = 0, fall.end = impact.begin, ..., rest.end = finite_frames. With K the
// kinetic energy and P its peak (first frame p of the largest value):
// - fall ends at the first contact (first frame of contact area > 0) when a contact
//   series is given and has one, otherwise at p;
// - impact ends at the bottom of the drop read after both the first contact and p: the
//   first frame where K has fallen to impact_fraction * P, or, if a rebound comes first,
//   the lowest frame before it. That frame is the first of settling;
// - rest is the last run of frames with K <= rest_fraction * P that reaches the end of the
//   series; a run still moving at its last frame, or cut short by a non-finite K, has none;
// - settling is what lies between.
// A series that never moves (P = 0) is at rest throughout. Only finite K are read: the
// frames from the first non-finite one belong to no phase.
struct RunPhases {
  FrameRange fall;
  FrameRange impact;
  FrameRange settling;
  FrameRange rest;
  int finite_frames = 0;      // frames before the first non-finite kinetic energy
  int peak_frame = -1;        // p, -1 without a finite frame
  double peak_kinetic = 0.0;  // P, J
  int first_contact = -1;     // -1 without contact series or contact
  double rest_time = 0.0;     // s, time of the first rest frame; NaN when never at rest
};

// `times` (s, increasing) and `kinetic` (J) per frame, the same length; `contact_area`
// (m^2, e.g. ContactAreas::any_area per frame) empty or the same length. A mismatch of
// lengths or times that do not increase throws std::invalid_argument.
RunPhases run_phases(std::span<const double> times, std::span<const double> kinetic,
                     std::span<const double> contact_area = {}, const PhaseOptions& options = {});

}  // namespace clothcmp
